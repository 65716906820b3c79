"""`aofield apply --engine spu` through the command line: the trace, the statistics and the
result against the reference engine, bad values, and the spu engine's rows in the report."""
import json
import math
import os
import re
import subprocess
import tempfile
import unittest

import gltf_writer as gw

AOFIELD = os.environ["AOFIELD"]
CAMERA = "eye=0,4,6;target=0,0.5,0;up=0,1,0;fov=50"


def run(*args):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=900)


class SpuCli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.d = cls.tmp.name
        cls.scene = os.path.join(cls.d, "sp.gltf")
        gw.write(cls.scene, gw.sphere_scene(res=(8, 8, 8), padding=1.5))
        cls.fields = os.path.join(cls.d, "f")
        cls.gbuffer = os.path.join(cls.d, "g.exr")
        for args in (("bake", cls.scene, "-o", cls.fields, "--cube", "16", "--quiet"),
                     ("gbuffer", cls.scene, "--camera", CAMERA, "--size", "200x120", "-o", cls.gbuffer)):
            r = run(*args)
            assert r.returncode == 0, r.stderr
        cls.reference = os.path.join(cls.d, "ref.exr")
        r = run("apply", cls.scene, "--gbuffer", cls.gbuffer, "--fields", cls.fields, "-o", cls.reference)
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.d, name)

    def ok(self, *args):
        r = run(*args)
        self.assertEqual(r.returncode, 0, "aofield %s failed: %s" % (" ".join(map(str, args)), r.stderr))
        return r

    def apply(self, out, *extra):
        return ("apply", self.scene, "--gbuffer", self.gbuffer, "--fields", self.fields, "-o", out, "--engine", "spu",
                *extra)

    def max_difference(self, a, b):
        return json.loads(self.ok("compare", a, b, "--json").stdout)["max"]

    def test_trace_stats_and_result(self):
        for spus, tile in ((3, 32), (6, 16), (1, 64)):
            with self.subTest(spus=spus, tile=tile):
                out, trace, stats = (self.path("spu_%d_%d.%s" % (spus, tile, ext)) for ext in ("exr", "trace.json",
                                                                                               "stats.json"))
                r = self.ok(*self.apply(out, "--spus", spus, "--tile", tile, "--ls-kib", 256, "--trace", trace,
                                        "--stats", stats, "--bench", 2))
                # with --bench, stdout is the one bench line; the frame summary is on stderr
                self.assertRegex(r.stdout, r"^apply ms: median [0-9.]+ min [0-9.]+ max [0-9.]+\n$")
                self.assertRegex(r.stderr, r"spu: frame [0-9.]+ ms simulated on %d SPUs" % spus)
                self.assertLessEqual(self.max_difference(out, self.reference), 1 / 255)

                with open(trace) as f:
                    events = json.load(f)["traceEvents"]
                tracks = {e["tid"]: e["args"]["name"] for e in events
                          if e["ph"] == "M" and e["name"] == "thread_name"}
                spu_tracks = sorted(n for n in tracks.values() if re.fullmatch(r"SPU \d+", n))
                self.assertEqual(spu_tracks, sorted("SPU %d" % s for s in range(spus)))
                slices = [e for e in events if e["ph"] == "X"]
                self.assertTrue(slices)
                for e in slices:
                    self.assertIn(e["tid"], tracks)
                    self.assertGreaterEqual(e["ts"], 0)
                    self.assertGreaterEqual(e["dur"], 0)
                # Every SPU track that ran a job carries its slices.
                busy = {tracks[e["tid"]] for e in slices if tracks[e["tid"]] in spu_tracks}
                self.assertTrue(busy)

                with open(stats) as f:
                    s = json.load(f)
                ms_keys = [k for k in s if k.endswith("_ms")]
                self.assertTrue(ms_keys, sorted(s))
                self.assertTrue(all(s[k] > 0 and math.isfinite(s[k]) for k in ms_keys))
                self.assertEqual(s["spus"], spus)
                self.assertEqual(s["tile"], tile)
                self.assertTrue(0 < s["utilisation"] <= 1)
                self.assertTrue(0 <= s["dma_wait_share"] < 1)
                self.assertTrue(s["jobs"])
                for job in s["jobs"]:
                    self.assertLessEqual(job["ls_high_water_bytes"], 256 * 1024)
                    self.assertGreater(job["dma_bytes_in"], 0)

    def refuse(self, args, expect, outputs):
        r = run(*args)
        self.assertNotEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        self.assertEqual(len(lines), 1, r.stderr)
        self.assertIn(expect, lines[0])
        for o in outputs:
            self.assertFalse(os.path.exists(o), "%s written despite the error" % o)

    def test_bad_values(self):
        out, trace, stats = self.path("bad.exr"), self.path("bad_trace.json"), self.path("bad_stats.json")
        files = ("--trace", trace, "--stats", stats)
        for extra, expect in ((("--spus", 0), "--spus"), (("--spus", 65), "--spus"), (("--tile", 7), "--tile"),
                              (("--tile", 260), "--tile"), (("--ls-kib", 32), "--ls-kib"),
                              # Above the reserve, but a 64-pixel tile's buffers do not fit.
                              (("--ls-kib", 40), "local store overflow"),
                              (("--field-format", "float"), "rgba8"),
                              (("--job-tiles", "0x2"), "--job-tiles"), (("--job-tiles", "17"), "--job-tiles"),
                              (("--job-tiles", "2x"), "--job-tiles"), (("--job-tiles", "2x2x2"), "--job-tiles"),
                              (("--job-tiles", "-1"), "--job-tiles"), (("--job-tiles", "4294967297x1"), "--job-tiles")):
            with self.subTest(extra=extra):
                self.refuse(self.apply(out, *extra, *files), expect, (out, trace, stats))
        self.refuse(("apply", self.scene, "--gbuffer", self.gbuffer, "--fields", self.fields, "-o", out, "--spus", "2"),
                    "only to --engine spu", (out,))

    def test_jobs_over_several_tiles(self):
        single = self.path("jt_1.exr")
        self.ok(*self.apply(single, "--tile", 16, "--stats", self.path("jt_1.json")))
        for jt in ("2x2", "3"):  # 200x120 in 16-pixel tiles: 13 x 8
            with self.subTest(job_tiles=jt):
                out, stats = self.path("jt_%s.exr" % jt), self.path("jt_%s.json" % jt)
                self.ok(*self.apply(out, "--tile", 16, "--job-tiles", jt, "--stats", stats))
                self.assertEqual(self.max_difference(out, single), 0)
                with open(stats) as f:
                    s = json.load(f)
                w, h = (int(v) for v in (jt.split("x") + ["1"])[:2])
                self.assertEqual(s["job_tiles"], [w, h])
                self.assertEqual(s["totals"]["tiles"], 13 * 8)
                self.assertEqual(s["totals"]["jobs"], len(s["jobs"]))
                self.assertEqual(len(s["jobs"]), ((13 + w - 1) // w) * ((8 + h - 1) // h))
                self.assertGreater(s["totals"]["textures_reused"], 0)
                with open(self.path("jt_1.json")) as f:
                    one = json.load(f)["totals"]
                self.assertEqual(s["totals"]["texture_bytes"] + s["totals"]["texture_bytes_reused"],
                                 one["texture_bytes"])

    def test_report_lists_the_spu_engine(self):
        out = self.path("report")
        self.ok("report", self.scene, "-o", out, "--quick", "--size", "120x68", "--rays", "16")
        with open(os.path.join(out, "results.csv")) as f:
            header = f.readline().strip().split(",")
            rows = [dict(zip(header, l.strip().split(","))) for l in f]
        spu = [r for r in rows if r["engine"] == "spu"]
        self.assertTrue(spu)
        for r in spu:
            self.assertGreater(float(r["simulated_ms"]), 0)
            self.assertGreater(float(r["apply_ms"]), 0)
            self.assertLessEqual(float(r["max_diff_reference"]), 1 / 255)
            self.assertGreaterEqual(float(r["mae"]), 0)
        self.assertTrue(all(r["simulated_ms"] == "-" for r in rows if r["engine"] != "spu"))
        with open(os.path.join(out, "report.md")) as f:
            md = f.read()
        self.assertIn("Simulated target time", md)
        self.assertRegex(md, r"\| spu \| [0-9.]+ \| [0-9.]+ \|")


if __name__ == "__main__":
    unittest.main()
