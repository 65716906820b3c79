"""gbuffer, apply, truth, compare and report through the command line: a transformed
instance against the same geometry baked in place, the report's files, and bad input."""
import json
import math
import os
import subprocess
import tempfile
import unittest

import gltf_writer as gw

AOFIELD = os.environ["AOFIELD"]
CAMERA = "eye=2.5,3.2,4.5;target=0.6,0.3,-0.2;up=0,1,0;fov=55"


def run(*args):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=900)


def ok(test, *args):
    r = run(*args)
    test.assertEqual(r.returncode, 0, "aofield %s failed: %s" % (" ".join(map(str, args)), r.stderr))
    return r


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pos = [(x0, y0, z0), (x1, y0, z0), (x0, y1, z0), (x1, y1, z0), (x0, y0, z1), (x1, y0, z1), (x0, y1, z1), (x1, y1, z1)]
    faces = [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]
    idx = []
    for a, b, c, d in faces:
        idx += [a, b, c, a, c, d]
    return pos, idx


def trs_matrix(t, yaw_deg, s):
    c, n = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    rot = [[c, 0, n], [0, 1, 0], [-n, 0, c]]
    return [[rot[r][k] * s[k] for k in range(3)] + [t[r]] for r in range(3)]


def apply_matrix(m, p):
    return tuple(sum(m[r][k] * p[k] for k in range(3)) + m[r][3] for r in range(3))


class ApplyCli(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.d, name)

    def stats(self, a, b, *extra):
        return json.loads(ok(self, "compare", a, b, "--json", *extra).stdout)

    def test_transformed_instance_matches_geometry_baked_in_place(self):
        pos, idx = box((-0.5, 0.0, -0.4), (0.5, 0.6, 0.4))
        t, yaw, s = (0.6, 0.1, -0.3), 35.0, (1.3, 0.8, 1.0)
        ground = gw.quad(8.0)
        res = [12, 8, 12]
        instance = gw.document([
            {"name": "Crate", "pos": pos, "idx": idx, "extras": {"aofield": {"res": res, "padding": 0.6}},
             "node": {"translation": list(t), "rotation": [0, math.sin(math.radians(yaw) / 2), 0, math.cos(math.radians(yaw) / 2)],
                      "scale": list(s)}},
            {"name": "Ground", "pos": ground[0], "idx": ground[1]}])
        m = trs_matrix(t, yaw, s)
        baked = gw.document([
            {"name": "Crate", "pos": [apply_matrix(m, p) for p in pos], "idx": idx,
             "extras": {"aofield": {"res": res, "padding": 0.6}}},
            {"name": "Ground", "pos": ground[0], "idx": ground[1]}])
        results = {}
        for name, doc in (("instance", instance), ("inplace", baked)):
            scene = self.path(name + ".gltf")
            gw.write(scene, doc)
            ok(self, "bake", scene, "-o", self.path(name + "_f"), "--cube", "24", "--quiet")
            ok(self, "gbuffer", scene, "--camera", CAMERA, "--size", "240x135", "-o", self.path(name + "_g.exr"))
            ok(self, "apply", scene, "--gbuffer", self.path(name + "_g.exr"), "--fields", self.path(name + "_f"),
               "-o", self.path(name + "_ao.exr"))
            results[name] = self.path(name + "_ao.exr")
        ok(self, "truth", self.path("inplace.gltf"), "--gbuffer", self.path("inplace_g.exr"), "-o", self.path("t.exr"),
           "--rays", "128")
        between = self.stats(results["instance"], results["inplace"], "--below", "0.999")
        instance_err = self.stats(results["instance"], self.path("t.exr"), "--below", "0.999")
        inplace_err = self.stats(results["inplace"], self.path("t.exr"), "--below", "0.999")
        print("instance vs in place: MAE %.4f (p99 %.4f); vs truth: instance %.4f, in place %.4f" %
              (between["mae"], between["p99"], instance_err["mae"], inplace_err["mae"]))
        # The two boxes differ (object-unit padding, rotated vs axis-aligned), so the images differ
        # where one box reaches and the other does not; against truth the instance must be as good.
        self.assertGreater(between["count"], 800)
        self.assertLess(between["mae"], 0.05)
        self.assertLess(instance_err["mae"], 0.03)
        self.assertLess(instance_err["mae"], inplace_err["mae"] + 0.005)

    def scene(self):
        scene = self.path("sp.gltf")
        if not os.path.exists(scene):
            gw.write(scene, gw.sphere_scene(res=(8, 8, 8), padding=1.5))
        return scene

    def fields(self):
        out = self.path("f")
        if not os.path.exists(out):
            ok(self, "bake", self.scene(), "-o", out, "--cube", "16", "--quiet")
        return out

    def gbuffer(self, size="160x90"):
        g = self.path("g_%s.exr" % size)
        if not os.path.exists(g):
            ok(self, "gbuffer", self.scene(), "--camera", "eye=0,4,6;target=0,0.5,0;up=0,1,0;fov=50", "--size", size,
               "-o", g)
        return g

    def refuse(self, *args, expect=None, output=None):
        r = run(*args)
        self.assertNotEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        self.assertEqual(len(lines), 1, r.stderr)
        if expect:
            self.assertIn(expect, lines[0])
        if output:
            self.assertFalse(os.path.exists(output), "output written despite the error")

    def test_unknown_camera(self):
        out = self.path("g.exr")
        self.refuse("gbuffer", self.scene(), "--camera", "Nope", "-o", out, expect="no camera named 'Nope'", output=out)
        self.refuse("gbuffer", self.scene(), "--camera", "7", "-o", out, expect="out of range", output=out)
        self.refuse("gbuffer", self.scene(), "--camera", "eye=0,1,2;target=0,1,2;fov=40", "-o", out, expect="coincide",
                    output=out)
        for spec, expect in (("eye=2,2,2;target=0,0,0;up=0,0,0;fov=50", "up is the zero vector"),
                             ("eye=0,3,0;target=0,0,0;up=0,1,0;fov=50", "parallel"),
                             ("eye=1e300,0,0;target=-1e300,0,0;up=0,1,0;fov=50", "too far apart")):
            self.refuse("gbuffer", self.scene(), "--camera", spec, "-o", out, expect=expect, output=out)

    def test_gbuffer_without_header(self):
        out = self.path("ao.exr")
        # An AO image is an EXR, but not a G-buffer.
        ok(self, "apply", self.scene(), "--gbuffer", self.gbuffer(), "--fields", self.fields(), "-o", self.path("a.exr"))
        self.refuse("apply", self.scene(), "--gbuffer", self.path("a.exr"), "--fields", self.fields(), "-o", out,
                    expect="not an aofield G-buffer", output=out)
        self.refuse("truth", self.scene(), "--gbuffer", self.path("a.exr"), "-o", out, expect="not an aofield G-buffer",
                    output=out)

    def test_fields_directory_that_does_not_match(self):
        out = self.path("ao.exr")
        other = self.path("other.gltf")
        pos, idx = gw.uv_sphere(0.7, (0.0, 1.0, 0.0))
        gw.write(other, gw.document([{"name": "Sphere", "pos": pos, "idx": idx, "extras": {"aofield": {}}}]))
        self.refuse("apply", other, "--gbuffer", self.gbuffer(), "--fields", self.fields(), "-o", out,
                    expect="other geometry", output=out)
        renamed = self.path("renamed.gltf")
        doc = gw.sphere_scene(res=(8, 8, 8), padding=1.5)
        doc["nodes"][0]["name"] = "Ball"
        gw.write(renamed, doc)
        self.refuse("apply", renamed, "--gbuffer", self.gbuffer(), "--fields", self.fields(), "-o", out,
                    expect="no node 'Sphere'", output=out)
        self.refuse("apply", self.scene(), "--gbuffer", self.gbuffer(), "--fields", self.d, "-o", out,
                    expect="no manifest.json", output=out)

    def test_truth_of_objects_named_as_the_bake_names_them(self):
        # The sphere over the ground, no extras: baked with --object, measured against a truth
        # of the same occluders.  Without --object nothing is declared baked, and every mesh
        # occludes (said on stderr) rather than none.
        plain = self.path("plain.gltf")
        doc = gw.sphere_scene(res=(8, 8, 8), padding=1.5)
        del doc["nodes"][0]["extras"]
        gw.write(plain, doc)
        g = self.path("plain_g.exr")
        ok(self, "gbuffer", plain, "--camera", "eye=0,4,6;target=0,0.5,0;up=0,1,0;fov=50", "--size", "160x90", "-o", g)
        named, every, undeclared = self.path("named.exr"), self.path("all.exr"), self.path("undeclared.exr")
        ok(self, "truth", plain, "--gbuffer", g, "-o", named, "--rays", "64", "--object", "Sphere")
        ok(self, "truth", plain, "--gbuffer", g, "-o", every, "--rays", "64", "--occluders", "all")
        r = ok(self, "truth", plain, "--gbuffer", g, "-o", undeclared, "--rays", "64")
        self.assertIn("every mesh occludes", r.stderr)
        self.assertEqual(self.stats(undeclared, every)["max"], 0.0)
        # The sphere alone: the ground under it as shaded as with every mesh (the ground casts
        # nothing on itself), but the sphere's underside no longer sees the ground.
        self.assertGreater(self.stats(named, every)["max"], 0.1)
        ok(self, "bake", plain, "-o", self.path("pf"), "--object", "Sphere", "--cube", "16", "--quiet")
        ao = self.path("ao.exr")
        ok(self, "apply", plain, "--gbuffer", g, "--fields", self.path("pf"), "-o", ao)
        # The field holds the sphere alone: closer to the truth of the sphere than to that of both.
        self.assertLess(self.stats(ao, named)["mae"], self.stats(ao, every)["mae"])
        self.assertEqual(self.stats(ao, named)["mae"], self.stats(ao, self.truth_of_extras_scene(g))["mae"])
        self.refuse("truth", plain, "--gbuffer", g, "-o", self.path("x.exr"), "--object", "Lamp",
                    expect="no node named 'Lamp'", output=self.path("x.exr"))
        self.refuse("truth", plain, "--gbuffer", g, "-o", self.path("x.exr"), "--object", "Sphere", "--occluders",
                    "all", expect="does not go with --occluders all", output=self.path("x.exr"))

    def test_truth_of_a_named_object_leaves_out_its_descendant_objects(self):
        # Parent (a sphere with a field) holds Child (another, with its own field) 2 m away:
        # `bake --object Parent` bakes the parent alone, and the truth of --object Parent is of it alone.
        spos, sidx = gw.uv_sphere(1.0, (0.0, 1.2, 0.0), 24, 12)
        gpos, gidx = gw.quad()
        doc = gw.document([{"name": "Parent", "pos": spos, "idx": sidx, "extras": {"aofield": {"res": [6, 6, 6]}},
                            "node": {"children": [1]}},
                           {"name": "Child", "pos": spos, "idx": sidx, "extras": {"aofield": {"res": [6, 6, 6]}},
                            "node": {"translation": [3.0, 0.0, 0.0]}},
                           {"name": "Ground", "pos": gpos, "idx": gidx}])
        doc["scenes"][0]["nodes"] = [0, 2]
        nested = self.path("nested.gltf")
        gw.write(nested, doc)
        g = self.path("nested_g.exr")
        ok(self, "gbuffer", nested, "--camera", "eye=1.5,5,7;target=1.5,0.5,0;up=0,1,0;fov=50", "--size", "96x54",
           "-o", g)
        parent, both = self.path("t_parent.exr"), self.path("t_both.exr")
        ok(self, "truth", nested, "--gbuffer", g, "-o", parent, "--rays", "32", "--object", "Parent")
        ok(self, "truth", nested, "--gbuffer", g, "-o", both, "--rays", "32")
        self.assertGreater(self.stats(parent, both)["max"], 0.1)  # the child's shadow is not the parent's
        ok(self, "bake", nested, "-o", self.path("nf"), "--object", "Parent", "--cube", "16", "--quiet")
        ao = self.path("nested_ao.exr")
        ok(self, "apply", nested, "--gbuffer", g, "--fields", self.path("nf"), "-o", ao)
        self.assertLess(self.stats(ao, parent)["mae"], self.stats(ao, both)["mae"])

    def truth_of_extras_scene(self, g):
        t = self.path("extras_truth.exr")
        ok(self, "truth", self.scene(), "--gbuffer", g, "-o", t, "--rays", "64")
        return t

    def test_enclosing_field_gives_the_same_ao_in_both_formats(self):
        # Inside a closed room every voxel sees the whole sphere: A = 1 and a zero axis, which
        # RGBA8 stores as bytes 127 or 128 (a decoded length of up to sqrt(3) / 255). That must
        # read as "no direction" like the float field's exact zero, not as the axis (1, 1, 1).
        pos, idx = box((-2, -2, -2), (2, 2, 2))
        inward = [i for t in range(0, len(idx), 3) for i in (idx[t], idx[t + 2], idx[t + 1])]
        up = gw.quad(0.5, -1.0)
        down = (up[0], [up[1][k] for k in (0, 2, 1, 3, 5, 4)])
        down = ([(x, 1.0, z) for x, _, z in down[0]], down[1])
        scene = self.path("room.gltf")
        gw.write(scene, gw.document([
            {"name": "Room", "pos": pos, "idx": inward, "extras": {"aofield": {"res": [8, 8, 8], "padding": 0.5}}},
            {"name": "FloorMat", "pos": up[0], "idx": up[1]},
            {"name": "CeilingMat", "pos": down[0], "idx": down[1]}]))
        ok(self, "bake", scene, "-o", self.path("room_f"), "--cube", "16", "--quiet")
        g = self.path("room_g.exr")
        ok(self, "gbuffer", scene, "--camera", "eye=0,0,1.9;target=0,0,0;up=0,1,0;fov=100", "--size", "160x120",
           "-o", g)
        common = ("apply", scene, "--gbuffer", g, "--fields", self.path("room_f"))
        ok(self, *common, "-o", self.path("room_float.exr"), "--field-format", "float")
        for engine in ("reference", "gl", "spu"):
            out = self.path("room_%s.exr" % engine)
            ok(self, *common, "-o", out, "--engine", engine)
            d = self.stats(out, self.path("room_float.exr"))
            print("room, %s RGBA8 against float: MAE %.4f, max %.4f" % (engine, d["mae"], d["max"]))
            self.assertEqual(d["count"], 160 * 120)
            self.assertLess(d["mae"], 0.003, engine)
            self.assertLess(d["max"], 3 / 255, engine)

    def test_outputs_never_replace_inputs(self):
        g, fields = self.gbuffer(), self.fields()
        field_file = [n for n in os.listdir(fields) if n.endswith(".aofield.exr")][0]
        with open(g, "rb") as f:
            g_bytes = f.read()
        common = ("apply", self.scene(), "--gbuffer", g, "--fields", fields)
        for extra, flag in ((("-o", g), "--output"), (("-o", self.path("a.exr"), "--png", g), "--png"),
                            (("-o", os.path.join(fields, field_file)), "--output"),
                            (("-o", os.path.join(fields, "manifest.json")), "--output"),
                            (("-o", self.scene()), "--output")):
            self.refuse(*common, *extra, expect=flag)
        self.refuse("truth", self.scene(), "--gbuffer", g, "-o", g, expect="--gbuffer, which this command reads")
        self.refuse("truth", self.scene(), "--gbuffer", g, "-o", self.path("t.exr"), "--png", g, expect="--png")
        self.refuse("gbuffer", self.scene(), "--camera", "eye=0,4,6;target=0,0.5,0;up=0,1,0;fov=50", "-o",
                    self.scene(), expect="the scene, which this command reads")
        # through another spelling of the same path
        self.refuse(*common, "-o", os.path.join(self.d, ".", os.path.basename(g)), expect="--gbuffer")
        with open(g, "rb") as f:
            self.assertEqual(f.read(), g_bytes)
        self.assertFalse(os.path.exists(self.path("a.exr")))
        ok(self, "apply", self.scene(), "--gbuffer", g, "--fields", fields, "-o", self.path("after.exr"))

    def test_compare_refuses_other_sizes(self):
        a, b = self.path("a.exr"), self.path("b.exr")
        ok(self, "apply", self.scene(), "--gbuffer", self.gbuffer("160x90"), "--fields", self.fields(), "-o", a)
        ok(self, "apply", self.scene(), "--gbuffer", self.gbuffer("80x45"), "--fields", self.fields(), "-o", b)
        self.refuse("compare", a, b, expect="80x45")

    def test_engines_and_bench_line(self):
        a, b = self.path("ref.exr"), self.path("gl.exr")
        r = ok(self, "apply", self.scene(), "--gbuffer", self.gbuffer(), "--fields", self.fields(), "-o", a,
               "--bench", "3", "--png", self.path("ref.png"))
        self.assertRegex(r.stdout, r"apply ms: median [0-9.]+ min [0-9.]+ max [0-9.]+")
        ok(self, "apply", self.scene(), "--gbuffer", self.gbuffer(), "--fields", self.fields(), "-o", b, "--engine", "gl")
        self.assertLessEqual(self.stats(a, b)["max"], 1 / 255)
        with open(self.path("ref.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_outputs_appear_together_or_not_at_all(self):
        common = ("apply", self.scene(), "--gbuffer", self.gbuffer(), "--fields", self.fields())
        ao, png = self.path("p1.exr"), self.path("p1.png")
        # an output that cannot be written is found before the apply, and nothing is written
        self.refuse(*common, "-o", ao, "--png", self.path("missing/p1.png"), expect="--png", output=ao)
        os.mkdir(self.path("a_dir"))
        self.refuse(*common, "--engine", "spu", "-o", ao, "--png", png, "--trace", self.path("a_dir"),
                    expect="--trace", output=ao)
        self.assertFalse(os.path.exists(png))
        self.refuse(*common, "-o", ao, "--png", ao, expect="names the same file as --output", output=ao)
        cwd = os.getcwd()
        os.chdir(self.d)
        try:  # one file spelt two ways, before it exists
            self.refuse(*common, "-o", "p1.exr", "--png", "./p1.exr", expect="names the same file as --output",
                        output=ao)
        finally:
            os.chdir(cwd)
        # a refused run leaves the outputs of the run before it as they were
        ok(self, *common, "-o", ao, "--png", png)
        with open(ao, "rb") as f:
            before = f.read()
        os.remove(png)
        self.refuse(*common, "-o", ao, "--png", self.path("nope/x.png"), expect="--png")
        with open(ao, "rb") as f:
            self.assertEqual(f.read(), before)
        self.assertEqual(sorted(n for n in os.listdir(self.d) if n.startswith(".")), [])
        # a long name (here 230 bytes of NAME_MAX's 255) is written: temporary names stay short
        long_name = self.path("a" * 226 + ".exr")
        ok(self, *common, "-o", long_name)
        self.assertTrue(os.path.isfile(long_name))
        # truth and gbuffer check theirs before their work, too
        self.refuse("truth", self.scene(), "--gbuffer", self.gbuffer(), "--rays", "4", "-o", self.path("t.exr"),
                    "--png", self.path("missing/t.png"), expect="--png", output=self.path("t.exr"))
        self.refuse("gbuffer", self.scene(), "--camera", "eye=0,4,6;target=0,0.5,0;up=0,1,0;fov=50", "-o",
                    self.path("missing/g.exr"), expect="--output")

    def test_report_quick(self):
        out = self.path("report")
        ok(self, "report", self.scene(), "-o", out, "--quick", "--size", "120x68", "--rays", "32")
        for name in ("report.md", "results.csv", "error_vs_bake_time.png", "error_vs_apply_time.png", "ao.png",
                     "truth.png", "error.png"):
            self.assertGreater(os.path.getsize(os.path.join(out, name)), 0, name)
        with open(os.path.join(out, "results.csv")) as f:
            header = f.readline().strip().split(",")
            rows = [dict(zip(header, l.strip().split(","))) for l in f]
        engines = {r["engine"] for r in rows}
        self.assertTrue({"reference", "gl"} <= engines)
        self.assertTrue(all(float(r["mae"]) >= 0 for r in rows if r["mae"] != "-"))
        # Error against bake time per bake method: the default raster bake and a raycast bake.
        methods = {r["method"] for r in rows if r["section"] in ("sweep", "method")}
        self.assertTrue({"raster", "raycast"} <= methods, methods)
        raycast = [r for r in rows if r["section"] == "method" and r["method"] == "raycast"]
        self.assertTrue(raycast and all(float(r["bake_s"]) > 0 and float(r["voxels"]) > 0 for r in raycast))
        with open(os.path.join(out, "report.md")) as f:
            self.assertIn("## Bake method and shortcuts", f.read())
        before = sorted(os.listdir(out))
        self.assertFalse([n for n in before if n.startswith(".")], before)  # no staging left
        # A second report replaces the first whole (its fields/ directory included); one that
        # fails leaves the directory as it was: here results.csv cannot be replaced.
        ok(self, "report", self.scene(), "-o", out, "--quick", "--size", "120x68", "--rays", "32")
        self.assertEqual(sorted(os.listdir(out)), before)
        os.remove(os.path.join(out, "results.csv"))
        os.mkdir(os.path.join(out, "results.csv"))
        md = os.path.getmtime(os.path.join(out, "report.md"))
        r = run("report", self.scene(), "-o", out, "--quick", "--size", "120x68", "--rays", "32")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("results.csv", r.stderr)
        self.assertEqual(sorted(os.listdir(out)), before)
        self.assertEqual(os.path.getmtime(os.path.join(out, "report.md")), md)
        # A report that fails inside its sweep (a field it cannot bake) removes what it made.
        pos, idx = gw.uv_sphere()
        broken = self.path("broken.gltf")
        gw.write(broken, gw.document([{"name": "Ball", "pos": pos, "idx": idx,
                                       "extras": {"aofield": {"res": [300, 8, 8]}}}]))
        fresh = self.path("fresh/report")
        r = run("report", broken, "-o", fresh, "--quick", "--size", "120x68", "--rays", "32")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("out of range", r.stderr)
        self.assertFalse(os.path.exists(self.path("fresh")))


if __name__ == "__main__":
    unittest.main()
