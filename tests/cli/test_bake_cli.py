"""aofield bake through its command line: outputs, determinism and every bad-input case."""
import base64
import filecmp
import json
import os
import shutil
import struct
import subprocess
import tempfile
import unittest

import gltf_reading as gr
import gltf_writer as gw

AOFIELD = os.environ["AOFIELD"]


def run(*args, **kw):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=600, **kw)


class BakeCli(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def scene(self, doc, name="scene.gltf"):
        path = os.path.join(self.dir, name)
        gw.write(path, doc)
        return path

    def test_outputs_and_manifest(self):
        scene = self.scene(gw.sphere_scene())
        out = os.path.join(self.dir, "out")
        r = run("bake", scene, "-o", out, "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        summary = json.loads(r.stdout)
        self.assertEqual(summary["voxels"], 216)
        with open(os.path.join(out, "manifest.json")) as f:
            m = json.load(f)
        self.assertEqual(m["input"]["file"], scene)
        self.assertEqual(len(m["input"]["sha256"]), 64)
        (entry,) = m["objects"]
        self.assertEqual(entry["node"], "Sphere")
        self.assertEqual(entry["settings"]["res"], [6, 6, 6])
        self.assertEqual(entry["settings"]["cube"], 32)
        self.assertEqual(len(entry["world_transform"]), 16)
        self.assertIn("bake_seconds", entry)
        for name in ("Sphere.aofield", "Sphere.aofield.exr"):
            self.assertTrue(os.path.getsize(os.path.join(out, name)) > 0)
        with open(os.path.join(out, "Sphere.aofield"), "rb") as f:
            data = f.read()
        self.assertEqual(data[:8], b"AOFIELD\0")
        resx, resy, resz, pitch = struct.unpack_from("<4I", data, 16)
        self.assertEqual((resx, resy, resz, pitch), (6, 6, 6, 32))
        self.assertEqual(len(data), 128 + 32 * 6 * 6)
        # no temporary files are left behind
        self.assertEqual(sorted(os.listdir(out)), ["Sphere.aofield", "Sphere.aofield.exr", "manifest.json"])

    def test_outputs_appear_together_or_not_at_all(self):
        scene = self.scene(gw.sphere_scene())
        out = os.path.join(self.dir, "out")
        os.makedirs(os.path.join(out, "Sphere.aofield"))  # a directory where a field file goes
        r = run("bake", scene, "-o", out, "--cube", "16", "--quiet")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("Sphere.aofield: is in the way", r.stderr)
        self.assertEqual(os.listdir(out), ["Sphere.aofield"])  # no field, no manifest, no staging
        # -o that is a file, or under one, fails before the bake and the file is kept
        a_file = os.path.join(self.dir, "a_file")
        with open(a_file, "w") as f:
            f.write("keep")
        for target in (a_file, os.path.join(a_file, "sub")):
            r = run("bake", scene, "-o", target, "--cube", "16", "--quiet")
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("cannot create output directory", r.stderr)
        with open(a_file) as f:
            self.assertEqual(f.read(), "keep")
        # a refused bake into a new directory makes no directory (a failed remote bake: test_server_api)
        r = run("bake", scene, "-o", os.path.join(self.dir, "new", "deeper"), "--object", "NoSuchNode")
        self.assertNotEqual(r.returncode, 0)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "new")))

    def test_file_names_are_unique_whatever_the_node_names(self):
        field = {"aofield": {"res": [4, 4, 4]}}
        meshes = []
        for k, name in enumerate(["a b", "a/b", "a_b_1", ".hidden", "caf\u00e9"]):
            pos, idx = gw.uv_sphere(0.5, (3.0 * k, 1.0, 0.0), 12, 6)
            meshes.append({"name": name, "pos": pos, "idx": idx, "extras": field})
        scene = self.scene(gw.document(meshes))
        out = os.path.join(self.dir, "out")
        r = run("bake", scene, "-o", out, "--cube", "16", "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "manifest.json")) as f:
            runtime = {e["node"]: e["files"]["runtime"] for e in json.load(f)["objects"]}
        # "a/b" (node 1) clashes with "a b"; "a_b_1" is node 2's own name, so node 1 gets "_1" twice
        self.assertEqual(runtime, {"a b": "a_b.aofield", "a/b": "a_b_1_1.aofield", "a_b_1": "a_b_1.aofield",
                                   ".hidden": "_.hidden.aofield", "caf\u00e9": "caf__.aofield"})
        self.assertEqual(len(os.listdir(out)), 2 * 5 + 1)
        # the names depend on node order, not on the order --object gives the nodes in
        r = run("bake", scene, "-o", os.path.join(self.dir, "named"), "--cube", "16", "--quiet", "--object", "a/b",
                "--object", "a b")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(self.dir, "named", "manifest.json")) as f:
            named = {e["node"]: e["files"]["runtime"] for e in json.load(f)["objects"]}
        self.assertEqual(named, {"a b": "a_b.aofield", "a/b": "a_b_1.aofield"})

    def test_same_bytes_at_any_thread_count(self):
        scene = self.scene(gw.sphere_scene(res=(7, 5, 6)))
        outs = []
        for threads in (1, 2, 3):
            out = os.path.join(self.dir, "t%d" % threads)
            r = run("bake", scene, "-o", out, "--threads", threads, "--quiet")
            self.assertEqual(r.returncode, 0, r.stderr)
            outs.append(out)
        for out in outs[1:]:
            for name in ("Sphere.aofield", "Sphere.aofield.exr"):
                self.assertTrue(filecmp.cmp(os.path.join(outs[0], name), os.path.join(out, name), shallow=False), name)

    def test_object_flag_and_nothing_to_bake(self):
        pos, idx = gw.uv_sphere()
        scene = self.scene(gw.document([{"name": "Ball", "pos": pos, "idx": idx}]))
        out = os.path.join(self.dir, "none")
        r = run("bake", scene, "-o", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("nothing baked", r.stderr)
        self.assertFalse(os.path.exists(out))
        r = run("bake", scene, "-o", out, "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("nothing baked", " ".join(json.loads(r.stdout)["warnings"]))
        r = run("bake", scene, "-o", out, "--object", "Ball", "--res", "4,4,4", "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(out, "Ball.aofield")))

    def test_no_progress_bar_when_not_a_terminal(self):
        scene = self.scene(gw.sphere_scene(res=(4, 4, 4)))
        r = run("bake", scene, "-o", os.path.join(self.dir, "o"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("\r", r.stderr)

    def test_help_on_the_subcommand(self):
        r = run("bake", "--help")
        self.assertEqual(r.returncode, 0)
        for flag in ("--object", "--res", "--cube", "--gl", "--threads", "--quiet", "--json"):
            self.assertIn(flag, r.stdout)

    # Bad input: a one-line error naming the file and the problem, a non-zero exit, no output.
    def refuse(self, scene_path, *extra, expect=None):
        out = os.path.join(self.dir, "bad_out")
        r = run("bake", scene_path, "-o", out, *extra)
        self.assertNotEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        self.assertEqual(len(lines), 1, r.stderr)
        if expect:
            self.assertIn(expect, lines[0])
        self.assertFalse(os.path.exists(out) and os.listdir(out), "partial output written")
        return lines[0]

    def test_missing_file(self):
        path = os.path.join(self.dir, "missing.gltf")
        self.assertIn(path, self.refuse(path, expect="no such file"))

    def test_directory_instead_of_file(self):
        self.refuse(self.dir, expect="directory")

    def test_malformed_gltf(self):
        path = os.path.join(self.dir, "broken.gltf")
        with open(path, "w") as f:
            f.write('{"asset": {"version": "2.0"}, "nodes": [')
        self.assertIn(path, self.refuse(path, expect="malformed"))

    def test_malformed_glb(self):
        path = os.path.join(self.dir, "broken.glb")
        with open(path, "wb") as f:
            f.write(b"glTF" + struct.pack("<II", 2, 1000) + b"\0" * 20)
        self.assertIn(path, self.refuse(path, expect="malformed GLB"))

    def test_node_without_geometry(self):
        doc = gw.sphere_scene()
        doc["nodes"].append({"name": "Empty", "extras": {"aofield": {"res": [4, 4, 4]}}})
        doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
        self.refuse(self.scene(doc), expect="'Empty' has no triangle geometry")

    def test_singular_node_transform(self):
        doc = gw.sphere_scene()
        doc["nodes"][0]["scale"] = [1, 0, 1]
        self.refuse(self.scene(doc), expect="'Sphere': its world transform is singular")
        # a field baked before its node was flattened is refused by the apply, naming it
        good, flat = self.scene(gw.sphere_scene(), "good.gltf"), self.scene(doc, "flat.gltf")
        out = os.path.join(self.dir, "f")
        self.assertEqual(run("bake", good, "-o", out, "--cube", "16", "--quiet").returncode, 0)
        g = os.path.join(self.dir, "g.exr")
        self.assertEqual(run("gbuffer", good, "--camera", "eye=0,4,6;target=0,0.5,0;up=0,1,0;fov=50", "--size",
                             "32x18", "-o", g).returncode, 0)
        r = run("apply", flat, "--gbuffer", g, "--fields", out, "-o", os.path.join(self.dir, "ao.exr"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("node 'Sphere' has a singular world transform", r.stderr)

    def test_unknown_object(self):
        self.refuse(self.scene(gw.sphere_scene()), "--object", "Nope", expect="no node named 'Nope'")

    def test_non_finite_vertex(self):
        pos, idx = gw.uv_sphere()
        pos[5] = (float("nan"), 0.0, 0.0)
        doc = gw.document([{"name": "S", "pos": pos, "idx": idx, "extras": {"aofield": {}}}])
        self.refuse(self.scene(doc), expect="non-finite")

    def test_index_out_of_range(self):
        pos, idx = gw.uv_sphere()
        idx[7] = len(pos) + 5
        doc = gw.document([{"name": "S", "pos": pos, "idx": idx, "extras": {"aofield": {}}}])
        self.refuse(self.scene(doc), expect="out of range")

    def test_res_out_of_range(self):
        self.refuse(self.scene(gw.sphere_scene(res=(8, 0, 8)), "zero.gltf"), expect="out of range")
        self.refuse(self.scene(gw.sphere_scene(res=(8, 257, 8)), "big.gltf"), expect="out of range")
        self.refuse(self.scene(gw.sphere_scene()), "--res", "4,0,4", expect="--res")

    def test_cube_out_of_range(self):
        scene = self.scene(gw.sphere_scene())
        self.refuse(scene, "--cube", "2", expect="--cube")
        self.refuse(scene, "--cube", "5000", expect="--cube")

    def baked_alpha(self, scene, out_name, node="Sphere"):
        """Bakes `scene` into self.dir/out_name; the runtime field's A bytes of `node`."""
        r = run("bake", scene, "-o", os.path.join(self.dir, out_name), "--quiet")
        self.assertEqual(r.returncode, 0, out_name + ": " + r.stderr)
        return self.runtime_alpha(os.path.join(self.dir, out_name), node)

    def assertAlphaWithin(self, alpha, reference, tolerance, label):
        self.assertEqual(len(alpha), len(reference), label)
        self.assertLessEqual(max(abs(a - b) for a, b in zip(alpha, reference)), tolerance, label)

    def runtime_alpha(self, out, name="Sphere"):
        with open(os.path.join(out, name + ".aofield"), "rb") as f:
            data = f.read()
        rx, ry, rz, pitch = struct.unpack_from("<4I", data, 16)
        return [data[128 + (z * ry + y) * pitch + 4 * x + 3]
                for z in range(rz) for y in range(ry) for x in range(rx)]

    def test_refine(self):
        # Adaptive refinement interpolates voxels whose lattice neighbours agree within the
        # tolerance (a fraction of 2 pi in the cone sums, so of A): on a sphere the field stays
        # within that of the unrefined bake, and the manifest records it.
        scene = self.scene(gw.sphere_scene(res=(12, 12, 12)))
        alphas, settings = {}, {}
        for tol in ("0", "0.05"):
            out = os.path.join(self.dir, "refine" + tol)
            r = run("bake", scene, "-o", out, "--method", "raster", "--refine", tol, "--quiet")
            self.assertEqual(r.returncode, 0, r.stderr)
            alphas[tol] = self.runtime_alpha(out)
            with open(os.path.join(out, "manifest.json")) as f:
                settings[tol] = json.load(f)["settings"]
        self.assertNotIn("refine_tolerance", settings["0"])
        self.assertEqual(settings["0.05"]["refine_tolerance"], 0.05)
        diffs = [abs(a - b) for a, b in zip(alphas["0"], alphas["0.05"])]
        self.assertGreater(sum(1 for d in diffs if d), 0, "nothing was interpolated")
        self.assertLessEqual(max(diffs), 0.05 * 255 + 1)
        for bad in ("-0.1", "0.6", "nan", "inf"):
            self.refuse(scene, "--refine", bad, expect="--refine")
        self.refuse(scene, "--refine", "0.02", "--server", "http://127.0.0.1:9", expect="--refine")

    @unittest.skipUnless(shutil.which("gltfpack"), "needs gltfpack (Debian package gltfpack)")
    def test_gltfpack_output_bakes_as_its_source(self):
        # gltfpack, as build pipelines run it: EXT_meshopt_compression (the fallback buffer
        # holds no data), with and without KHR_mesh_quantization's 14-bit positions, as .glb
        # and as .gltf beside a .bin or with the .bin embedded as a data URI. Each bakes the
        # field its source does: within 1/255 losslessly compressed (the triangles come in
        # another order), and within 2/255 quantised (14-bit positions move the surface by up
        # to half a step of the quantisation grid; 0 and 1 measured).
        scene = self.scene(gw.sphere_scene(res=(8, 8, 8)))
        plain = self.baked_alpha(scene, "plain")
        for name, flags, tolerance in (("lossless.glb", ["-cc", "-noq"], 1),
                                       ("quantised.glb", ["-cc"], 2),
                                       ("quantised.gltf", ["-c"], 2)):
            packed = os.path.join(self.dir, name)
            p = subprocess.run(["gltfpack", "-i", scene, "-o", packed, "-kn", "-ke"] + flags,
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(p.returncode, 0, p.stderr)
            with open(packed, "rb") as f:
                self.assertIn(b"EXT_meshopt_compression", f.read())
            variants = [(name, packed)]
            if name.endswith(".gltf"):
                with open(packed) as f:
                    doc = json.load(f)
                for b in doc["buffers"]:
                    if "uri" in b:
                        with open(os.path.join(self.dir, b["uri"]), "rb") as f:
                            b["uri"] = ("data:application/octet-stream;base64," +
                                        base64.b64encode(f.read()).decode())
                embedded = os.path.join(self.dir, "embedded.gltf")
                gw.write(embedded, doc)
                variants.append(("embedded.gltf", embedded))
            for label, path in variants:
                self.assertAlphaWithin(self.baked_alpha(path, "out-" + label), plain, tolerance, label)

    @unittest.skipUnless(shutil.which("gltfpack"), "needs gltfpack (Debian package gltfpack)")
    def test_skinned_and_morphed_meshes_bake_where_they_are_posed(self):
        # A ball beside a rock, both under the node with the field: once the ball placed 0.9
        # along x, once skinned to a joint there (the skinned node's own translation, which
        # glTF says to ignore, far off), once morphed there by a target of 1.8 at weight 0.5.
        # The same field (1/255: the float sums round differently); unposed, the ball sits in
        # the rock and the field differs.
        pos, idx = gw.uv_sphere(0.4, (0.0, 0.0, 0.0), 16, 8)
        rp, ri = gw.uv_sphere(0.3, (0.0, 0.0, 0.0), 16, 8)

        def scene(name, ball_node, extend=None):
            doc = gw.document([{"name": "Ball", "pos": pos, "idx": idx, "node": ball_node},
                               {"name": "Rock", "pos": rp, "idx": ri}])
            doc["nodes"].append({"name": "Prop", "extras": {"aofield": {"res": [8, 8, 8]}}, "children": [0, 1]})
            doc["scenes"] = [{"nodes": [2]}]
            if extend:
                extend(doc)
            return self.scene(doc, name)

        def add_accessor(doc, fmt, values, count, kind, component):
            buf = doc["buffers"][0]
            blob = bytearray(base64.b64decode(buf["uri"].split(",", 1)[1]))
            while len(blob) % 4:
                blob.append(0)
            doc["bufferViews"].append({"buffer": 0, "byteOffset": len(blob),
                                       "byteLength": struct.calcsize("<" + fmt * len(values))})
            blob.extend(struct.pack("<" + fmt * len(values), *values))
            buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()
            buf["byteLength"] = len(blob)
            doc["accessors"].append({"bufferView": len(doc["bufferViews"]) - 1, "componentType": component,
                                     "count": count, "type": kind})
            return len(doc["accessors"]) - 1

        def skinned(doc):
            n = len(pos)
            attributes = doc["meshes"][0]["primitives"][0]["attributes"]
            attributes["JOINTS_0"] = add_accessor(doc, "B", [0] * (4 * n), n, "VEC4", 5121)
            attributes["WEIGHTS_0"] = add_accessor(doc, "f", [1.0, 0.0, 0.0, 0.0] * n, n, "VEC4", 5126)
            doc["nodes"].append({"name": "Bone", "translation": [0.9, 0, 0]})
            doc["nodes"][2]["children"].append(3)
            doc["nodes"][0]["skin"] = 0
            doc["skins"] = [{"joints": [3]}]

        def morphed(doc):
            n = len(pos)
            target = add_accessor(doc, "f", [1.8, 0.0, 0.0] * n, n, "VEC3", 5126)
            doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": target}]
            doc["meshes"][0]["weights"] = [0.0]
            doc["nodes"][0]["weights"] = [0.5]

        plain = self.baked_alpha(scene("plain.gltf", {"translation": [0.9, 0, 0]}), "plain", "Prop")
        self.assertGreater(max(plain), 10)  # the ball occludes something
        for name, node, extend in (("skinned.gltf", {"translation": [9, 9, 9]}, skinned),
                                   ("morphed.gltf", {}, morphed)):
            self.assertAlphaWithin(self.baked_alpha(scene(name, node, extend), "out-" + name, "Prop"),
                                   plain, 1, name)
        unposed = self.baked_alpha(scene("unposed.gltf", {}), "unposed", "Prop")
        self.assertNotEqual(unposed, plain)

    def test_gpu_instanced_meshes_bake_as_their_copies(self):
        # Four nodes drawing one ball mesh, as gltfpack -mi writes them: one node with
        # EXT_mesh_gpu_instancing (float TRS; with -c also meshopt-compressed and quantised).
        # gltfpack drops the named node that carried the field, so it is put back as the
        # instanced node's parent. The field is the one the four copies bake: within 1/255
        # (the TRS products round differently from the four node transforms), 2/255
        # quantised (1 measured for both).
        pos, idx = gw.uv_sphere(0.4, (0.0, 0.0, 0.0), 16, 8)
        gp, gi = gw.quad()
        doc = gw.document([{"name": "Ball", "pos": pos, "idx": idx},
                           {"name": "Ground", "pos": gp, "idx": gi}])
        balls = [{"mesh": 0, "translation": [x, 0.4, z]}
                 for x, z in ((-1, -1), (1, -1), (-1, 1), (1.2, 1))]
        doc["nodes"] = [{"name": "Balls", "extras": {"aofield": {"res": [8, 4, 8]}},
                         "children": [2, 3, 4, 5]}, doc["nodes"][1]] + balls
        doc["scenes"] = [{"nodes": [0, 1]}]
        source = self.scene(doc)
        copies = self.baked_alpha(source, "copies", "Balls")
        for name, flags, tolerance in (("instanced.gltf", ["-noq"], 1),
                                       ("instanced-packed.gltf", ["-c"], 2)):
            packed = os.path.join(self.dir, name)
            p = subprocess.run(["gltfpack", "-i", source, "-o", packed, "-ke", "-mi"] + flags,
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(p.returncode, 0, p.stderr)
            with open(packed) as f:
                d = json.load(f)
            self.assertIn("EXT_mesh_gpu_instancing", d["extensionsRequired"])
            instanced = [i for i, n in enumerate(d["nodes"])
                         if "EXT_mesh_gpu_instancing" in n.get("extensions", {})]
            self.assertEqual(len(instanced), 1, d["nodes"])
            d["nodes"].append({"name": "Balls", "extras": {"aofield": {"res": [8, 4, 8]}},
                               "children": instanced})
            roots = d["scenes"][0]["nodes"]
            d["scenes"][0]["nodes"] = [n for n in roots if n not in instanced] + [len(d["nodes"]) - 1]
            gw.write(packed, d)
            self.assertAlphaWithin(self.baked_alpha(packed, "out-" + name, "Balls"), copies, tolerance, name)

    @unittest.skipUnless(shutil.which("draco_transcoder"), "needs draco_transcoder (Debian package draco)")
    def test_draco_compressed_scene_bakes_as_its_source(self):
        # KHR_draco_mesh_compression as Draco's own transcoder writes it (edgebreaker, the
        # vertices welded, positions quantised to 11 bits by default and 14 here). It drops
        # extras, so the field's request is put back. Within 2/255 of the source at both (an
        # 11-bit step is 1/100 of a unit over the 20-unit ground's span; 1 measured at each).
        source = self.scene(gw.sphere_scene(res=(8, 8, 8)))
        plain = self.baked_alpha(source, "plain")

        def transcoded(name, bits):
            packed = os.path.join(self.dir, name)
            p = subprocess.run(["draco_transcoder", "-i", source, "-o", packed, "-qp", bits],
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            doc, blob = gr.glb_parts(packed) if name.endswith(".glb") else (gr.gltf_json(packed), None)
            self.assertIn("KHR_draco_mesh_compression", doc["extensionsRequired"])
            for node in doc["nodes"]:
                if node.get("name") == "Sphere":
                    node["extras"] = {"aofield": {"res": [8, 8, 8], "padding": 1.0}}
            if blob is None:
                self.assertTrue(os.path.exists(os.path.join(self.dir, doc["buffers"][0]["uri"])))
                gw.write(packed, doc)
            else:
                gw.write_glb(packed, doc, blob)
            return packed

        for bits, tolerance in (("14", 2), ("11", 2)):
            alpha = self.baked_alpha(transcoded("draco-%s.glb" % bits, bits), "out-" + bits)
            self.assertAlphaWithin(alpha, plain, tolerance, bits)
        # The same as a .gltf beside its .bin: the same field, byte for byte.
        self.baked_alpha(transcoded("draco-14.gltf", "14"), "out-gltf")
        self.assertTrue(filecmp.cmp(os.path.join(self.dir, "out-gltf", "Sphere.aofield"),
                                    os.path.join(self.dir, "out-14", "Sphere.aofield"), shallow=False))

    def test_bad_flags(self):
        scene = self.scene(gw.sphere_scene())
        self.refuse(scene, "--gl", "vulkan", expect="--gl")
        self.refuse(scene, "--res", "4,4", expect="--res")


if __name__ == "__main__":
    unittest.main()
