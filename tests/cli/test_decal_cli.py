"""AO decals through the command line: the files a bake writes, the manifest entry, the apply on
every engine, and every bad-input case refused with a clear error and nothing written."""
import json
import math
import os
import struct
import subprocess
import tempfile
import unittest

import gltf_writer as gw

AOFIELD = os.environ["AOFIELD"]
CAMERA = "eye=0,2.5,2;target=0,0,0;up=0,1,0;fov=50"


def run(*args, **kw):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=600, **kw)


def slab(hx=0.6, h=0.08, hz=0.4, y0=0.0):
    """A closed box from y0 to y0 + h, counter-clockwise seen from outside."""
    p = [(x, y, z) for z in (-hz, hz) for y in (y0, y0 + h) for x in (-hx, hx)]
    faces = [(0, 2, 6, 4), (1, 5, 7, 3), (0, 4, 5, 1), (2, 3, 7, 6), (0, 1, 3, 2), (4, 6, 7, 5)]
    idx = []
    for a, b, c, d in faces:
        idx += [a, b, c, a, c, d]
    return p, idx


def decal_scene(decal, y0=0.0, ground=True):
    pos, idx = slab(y0=y0)
    meshes = [{"name": "Mat", "pos": pos, "idx": idx, "extras": {"aodecal": decal}}]
    if ground:
        gpos, gidx = gw.quad(10.0)
        meshes.append({"name": "Ground", "pos": gpos, "idx": gidx})
    return gw.document(meshes)


class DecalCli(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.dir, name)

    def scene(self, doc, name="scene.gltf"):
        gw.write(self.path(name), doc)
        return self.path(name)

    def bake(self, scene, out, *extra):
        r = run("bake", scene, "-o", out, "--quiet", *extra)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "manifest.json")) as f:
            return json.load(f)

    def test_files_manifest_and_runtime_header(self):
        scene = self.scene(decal_scene({"res": [64, 32], "plane": "auto", "height": 0.3}))
        m = self.bake(scene, self.path("out"))
        (entry,) = m["objects"]
        self.assertEqual(entry["kind"], "decal")
        self.assertEqual(entry["node"], "Mat")
        self.assertEqual(entry["files"], {"exr": "Mat.aodecal.exr", "runtime": "Mat.aodecal"})
        s = entry["settings"]
        self.assertEqual(s["res"], [64, 32])
        self.assertEqual(s["plane_source"], "auto")
        self.assertAlmostEqual(s["plane"][1], 1.0)
        self.assertAlmostEqual(s["plane"][3], 0.0, places=6)  # found the ground at y = 0
        with open(self.path("out/Mat.aodecal"), "rb") as f:
            data = f.read()
        self.assertEqual(data[:8], b"AODECAL\0")
        version, header, rx, ry, bx, by = struct.unpack_from("<6I", data, 8)
        self.assertEqual((version, header, rx, ry, bx, by), (1, 128, 64, 32, 16, 8))
        self.assertEqual(len(data), 128 + 16 * 8 * 16)  # DXT5: 16 bytes per 4x4 block
        # Same inputs, same bytes, at any thread count and on either GL backend (both are
        # llvmpipe here: the height field is rasterised alike).
        self.bake(scene, self.path("again"), "--threads", "2", "--gl", "egl")
        self.bake(scene, self.path("osmesa"), "--gl", "osmesa")
        for other in ("again", "osmesa"):
            for name in ("Mat.aodecal", "Mat.aodecal.exr"):
                with open(self.path("out/" + name), "rb") as a, open(self.path(other + "/" + name), "rb") as b:
                    self.assertEqual(a.read(), b.read(), other + "/" + name)

    def test_a_child_with_a_field_of_its_own_is_not_in_the_decal(self):
        decal = {"res": [64, 32], "plane": [0, 1, 0, 0], "height": 0.3}
        alone = self.bake(self.scene(decal_scene(decal), "alone.gltf"), self.path("alone"))
        doc = decal_scene(decal)
        pos, idx = slab(hx=0.1, h=0.2, hz=0.1)
        doc = gw.document([{"name": "Mat", "pos": slab()[0], "idx": slab()[1], "extras": {"aodecal": decal},
                            "node": {"children": [1]}},
                           {"name": "Cup", "pos": pos, "idx": idx, "extras": {"aofield": {"res": [4, 4, 4]}},
                            "node": {"translation": [0.3, 0.08, 0.0]}}])
        doc["scenes"][0]["nodes"] = [0]
        both = self.bake(self.scene(doc, "both.gltf"), self.path("both"))
        kinds = {e["node"]: e["kind"] for e in both["objects"]}
        self.assertEqual(kinds, {"Mat": "decal", "Cup": "field"})
        # the cup's occlusion is in its field only: the mat's decal is the mat's alone
        for name in ("Mat.aodecal", "Mat.aodecal.exr"):
            with open(self.path("alone/" + name), "rb") as a, open(self.path("both/" + name), "rb") as b:
                self.assertEqual(a.read(), b.read(), name)
        (cup,) = [e for e in both["objects"] if e["node"] == "Cup"]
        self.assertEqual(cup["triangles"], 12)
        self.assertEqual(len(alone["objects"]), 1)

    def test_default_res_follows_the_footprint(self):
        scene = self.scene(decal_scene({"plane": "auto", "height": 0.3}))
        (entry,) = self.bake(scene, self.path("out"))["objects"]
        u, v = entry["settings"]["res"]
        self.assertEqual(max(u, v), 128)
        self.assertTrue(64 <= min(u, v) <= 128)
        self.assertGreater(u, v)  # the slab is longer along x

    def test_apply_on_every_engine_darkens_the_ground_by_the_mat(self):
        scene = self.scene(decal_scene({"res": [64, 48], "plane": [0, 1, 0, 0], "height": 0.3}))
        self.bake(scene, self.path("f"))
        self.assertEqual(run("gbuffer", scene, "--camera", CAMERA, "--size", "160x90", "-o", self.path("g.exr")).returncode, 0)
        outs = {}
        for engine in ("reference", "gl", "spu"):
            out = self.path(engine + ".exr")
            r = run("apply", scene, "--gbuffer", self.path("g.exr"), "--fields", self.path("f"), "-o", out,
                    "--engine", engine)
            self.assertEqual(r.returncode, 0, engine + ": " + r.stderr)
            outs[engine] = out
        for engine in ("gl", "spu"):
            r = run("compare", outs[engine], outs["reference"], "--json")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertLessEqual(json.loads(r.stdout)["max"], 2.0 / 255, engine)
        # The decal does darken something: against an image of ones the reference differs.
        r = run("compare", outs["reference"], outs["reference"], "--json", "--below", "0.95")
        self.assertGreater(json.loads(r.stdout)["count"], 50)

    def test_seven_overlapping_decals_on_every_engine(self):
        # Each decal's decoder difference (Mesa's DXT5 against libsquish's) multiplies in where decals overlap.
        meshes = []
        for k in range(7):
            pos, idx = slab(hx=0.3, h=0.1, hz=0.15)
            a = 2 * math.pi * k / 7
            meshes.append({"name": "M%d" % k, "pos": pos, "idx": idx,
                           "extras": {"aodecal": {"res": [64, 48], "plane": [0, 1, 0, 0], "height": 0.4}},
                           "node": {"translation": [0.35 * math.cos(a), 0, 0.35 * math.sin(a)]}})
        gpos, gidx = gw.quad(10.0)
        meshes.append({"name": "Ground", "pos": gpos, "idx": gidx})
        scene = self.scene(gw.document(meshes))
        self.bake(scene, self.path("f"))
        g = self.path("g.exr")
        self.assertEqual(run("gbuffer", scene, "--camera", "eye=0,2.5,1.5;target=0,0,0;up=0,1,0;fov=50", "--size",
                             "320x180", "-o", g).returncode, 0)
        for engine in ("reference", "gl", "spu"):
            r = run("apply", scene, "--gbuffer", g, "--fields", self.path("f"), "-o", self.path(engine + ".exr"),
                    "--engine", engine)
            self.assertEqual(r.returncode, 0, r.stderr)
        for engine, bound in (("gl", 3.0 / 255), ("spu", 1.0 / 255)):
            r = run("compare", self.path(engine + ".exr"), self.path("reference.exr"), "--json")
            stats = json.loads(r.stdout)
            print("seven overlapping decals, %s against reference: max %.2f/255, bias %+.5f, MAE %.5f"
                  % (engine, stats["max"] * 255, stats["bias"], stats["mae"]))
            self.assertLessEqual(stats["max"], bound, engine)

    def refused(self, doc, needle, *extra):
        scene = self.scene(doc)
        out = self.path("bad")
        r = run("bake", scene, "-o", out, "--quiet", *extra)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(needle, r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertFalse(os.path.exists(out) and os.listdir(out), "nothing may be written")

    def test_object_that_does_not_touch_its_plane(self):
        self.refused(decal_scene({"res": [64, 64], "plane": [0, 1, 0, 0], "height": 0.3}, y0=0.5),
                     "does not touch its plane")

    def test_object_behind_its_plane(self):
        self.refused(decal_scene({"res": [64, 64], "plane": [0, -1, 0, -1], "height": 0.3}), "behind its plane")

    def test_zero_or_missing_height(self):
        self.refused(decal_scene({"res": [64, 64], "plane": "auto", "height": 0}), "height")
        self.refused(decal_scene({"res": [64, 64], "plane": "auto", "height": -1}), "height")
        self.refused(decal_scene({"res": [64, 64], "plane": "auto"}), "height is required")
        # below 1e-4 of the object's size (1.2 here) float precision would place the layers
        self.refused(decal_scene({"res": [64, 64], "plane": "auto", "height": 1e-5}), "too small for the object's size")
        self.bake(self.scene(decal_scene({"res": [16, 16], "plane": [0, 1, 0, 0], "height": 2e-4})), self.path("thin"))
        # exactly 1e-4 of the size (1.2, from float positions) is allowed
        self.bake(self.scene(decal_scene({"res": [16, 16], "plane": [0, 1, 0, 0], "height": 1.2e-4}), "exact.gltf"),
                  self.path("exact"))

    def test_res_out_of_range(self):
        self.refused(decal_scene({"res": [2, 64], "plane": "auto", "height": 0.3}), "out of range")
        self.refused(decal_scene({"res": [64, 5000], "plane": "auto", "height": 0.3}), "out of range")
        self.refused(decal_scene({"res": [64, 64], "plane": "auto", "height": 0.3}), "out of range", "--decal-res", "0,8")

    def test_malformed_plane(self):
        self.refused(decal_scene({"res": [64, 64], "plane": [0, 0, 0, 0], "height": 0.3}), "normal")
        self.refused(decal_scene({"res": [64, 64], "plane": "floor", "height": 0.3}), "plane")
        self.refused(decal_scene({"res": [64, 64], "plane": [0, 1, 0], "height": 0.3}), "plane")
        self.refused(decal_scene({"res": [64, 64], "plane": [0, 1e-300, 0, 1e300], "height": 0.3}), "too large")
        # a huge normal is scaled, not overflowed into "zero": [1e300, 0, 0, 0] faces +x (the slab is behind)
        self.refused(decal_scene({"res": [64, 64], "plane": [0, 1e300, 0, 0], "height": 0.3}, y0=0.5),
                     "does not touch its plane")
        self.refused(decal_scene({"res": [64, 64], "plane": [0, -1e300, 0, 0], "height": 0.3}), "lies behind")
        pos, idx = slab(h=0.0)  # a sheet of zero thickness in its plane
        self.refused(gw.document([{"name": "Mat", "pos": pos, "idx": idx,
                                   "extras": {"aodecal": {"plane": [0, 1, 0, 0], "height": 0.3}}}]), "lies flat")
        # thinner than a millionth of its size, by its geometry or its node's scale, it lies flat too
        pos, idx = slab(h=1e-12)
        self.refused(gw.document([{"name": "Mat", "pos": pos, "idx": idx,
                                   "extras": {"aodecal": {"plane": "auto", "height": 0.3}}}]), "lies flat")
        pos, idx = slab()
        self.refused(gw.document([{"name": "Mat", "pos": pos, "idx": idx, "node": {"scale": [1, 1e-12, 1]},
                                   "extras": {"aodecal": {"plane": [0, 1, 0, 0], "height": 0.3}}}]), "lies flat")
        # sunk into the plane with its top a hair above it: behind, not rising above it
        pos, idx = slab(h=0.5 + 1e-9, y0=-0.5)
        self.refused(gw.document([{"name": "Mat", "pos": pos, "idx": idx,
                                   "extras": {"aodecal": {"plane": [0, 1, 0, 0], "height": 0.3}}}]), "lies behind")
        self.refused(decal_scene({"res": [64, 64], "plane": [0, -1, 0, -0.5], "height": 0.3}), "lies behind its plane")
        # a solid object just behind its plane (top 0.02 under it) is behind it, not flat in it
        self.refused(decal_scene({"res": [64, 64], "plane": [0, 1, 0, 0.5], "height": 0.5}, y0=-0.6),
                     "lies behind its plane")

    def test_members_it_does_not_take_are_warned_of(self):
        doc = decal_scene({"res": [16, 16], "plane": [0, 1, 0, 0], "height": 0.3, "paddng": 0.1})
        doc["nodes"][1]["extras"] = {"aofield": {"res": [4, 4, 4], "resolution": 8}}
        r = run("bake", self.scene(doc), "-o", self.path("w"), "--quiet", "--json", "--cube", "16")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("node 0 'Mat' extras.aodecal has no member 'paddng' (it takes res, plane, height, padding); "
                      "ignored", r.stderr)
        self.assertIn("extras.aofield has no member 'resolution'", r.stderr)
        self.assertEqual(len(json.loads(r.stdout)["warnings"]), 2)

    def test_field_and_decal_on_one_node(self):
        doc = decal_scene({"res": [64, 64], "plane": "auto", "height": 0.3})
        doc["nodes"][0]["extras"]["aofield"] = {"res": [4, 4, 4]}
        self.refused(doc, "both extras.aofield and extras.aodecal")

    def test_singular_node_transform(self):
        doc = decal_scene({"res": [32, 32], "plane": [0, 1, 0, 0], "height": 0.3})
        doc["nodes"][0]["scale"] = [0, 1, 1]
        self.refused(doc, "node 'Mat' (aodecal): its world transform is singular")

    def test_bad_decal_options(self):
        scene = self.scene(decal_scene({"res": [64, 64], "plane": "auto", "height": 0.3}))
        for flags in (["--decal-method", "magic"], ["--decal-interior", "maybe"], ["--decal-azimuths", "1"],
                      ["--decal-rays", "0"], ["--decal-res", "64"]):
            r = run("bake", scene, "-o", self.path("bad"), "--quiet", *flags)
            self.assertNotEqual(r.returncode, 0, flags)
            self.assertFalse(os.path.exists(self.path("bad")), flags)

    def test_guesses_and_empty_decals_are_warned_of(self):
        floating = self.scene(decal_scene({"res": [32, 32], "plane": "auto", "height": 0.3}, ground=False), "f.gltf")
        r = run("bake", floating, "-o", self.path("f"), "--quiet", "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("warning: node 'Mat' (aodecal, plane auto): no upward-facing surface", r.stderr)
        self.assertEqual(len(json.loads(r.stdout)["warnings"]), 1)
        huge = self.scene(decal_scene({"res": [32, 32], "plane": [0, 1, 0, 0], "height": 1e4}), "h.gltf")
        r = run("bake", huge, "-o", self.path("h"), "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("warning: node 'Mat' (aodecal): the decal is empty", r.stderr)
        # on a ramp (y = 0.1 x) the probes under the footprint spread 0.096, above 0.1 x height
        pos, idx = slab(y0=0.06)
        ramp = [(-10.0, -1.0, -10.0), (10.0, 1.0, -10.0), (10.0, 1.0, 10.0), (-10.0, -1.0, 10.0)]
        doc = gw.document([{"name": "Mat", "pos": pos, "idx": idx,
                            "extras": {"aodecal": {"res": [32, 32], "plane": "auto", "height": 0.3}}},
                           {"name": "Ramp", "pos": ramp, "idx": [0, 2, 1, 0, 3, 2]}])
        r = run("bake", self.scene(doc, "ramp.gltf"), "-o", self.path("r"), "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("warning: node 'Mat' (aodecal, plane auto): the ground under it is not level", r.stderr)
        grounded = self.scene(decal_scene({"res": [32, 32], "plane": "auto", "height": 0.3}), "g.gltf")
        r = run("bake", grounded, "-o", self.path("g"), "--quiet", "--json")
        self.assertEqual((r.returncode, r.stderr), (0, ""))
        self.assertEqual(json.loads(r.stdout)["warnings"], [])

    def test_the_manifest_records_the_rays_cast(self):
        scene = self.scene(decal_scene({"res": [16, 16], "plane": [0, 1, 0, 0], "height": 0.3}))
        asked = self.bake(scene, self.path("r200"), "--decal-method", "raycast", "--decal-rays", "200")
        square = self.bake(scene, self.path("r196"), "--decal-method", "raycast", "--decal-rays", "196")
        self.assertEqual(asked["objects"][0]["settings"]["rays"], 196)  # 14 x 14 strata
        self.assertEqual(asked["objects"][0]["settings"]["bake_key"], square["objects"][0]["settings"]["bake_key"])
        with open(self.path("r200/Mat.aodecal.exr"), "rb") as a, open(self.path("r196/Mat.aodecal.exr"), "rb") as b:
            self.assertEqual(a.read(), b.read())

    def test_damaged_runtime_decal_is_refused_by_apply(self):
        scene = self.scene(decal_scene({"res": [32, 32], "plane": "auto", "height": 0.3}))
        self.bake(scene, self.path("f"))
        with open(self.path("f/Mat.aodecal"), "r+b") as f:
            f.truncate(200)
        self.assertEqual(run("gbuffer", scene, "--camera", CAMERA, "--size", "64x36", "-o", self.path("g.exr")).returncode, 0)
        r = run("apply", scene, "--gbuffer", self.path("g.exr"), "--fields", self.path("f"), "-o", self.path("a.exr"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("aodecal", r.stderr)
        self.assertFalse(os.path.exists(self.path("a.exr")))


if __name__ == "__main__":
    unittest.main()
