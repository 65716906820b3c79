"""aofield bake --shard K/N and --merge: the shards' union equals the whole bake, run one
after the other and through GNU parallel as docs/server.md shows; bad sets are refused."""
import filecmp
import json
import os
import shutil
import subprocess
import tempfile
import unittest

import gltf_writer as gw

AOFIELD = os.environ["AOFIELD"]


def run(*args, **kw):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=600, **kw)


def five_objects():
    meshes = []
    for i, res in enumerate((6, 4, 5, 4, 3)):
        pos, idx = gw.uv_sphere(0.4 + 0.1 * i, (2.0 * i, 1.0, 0.0), nu=16, nv=8)
        meshes.append({"name": "Obj%d" % i, "pos": pos, "idx": idx, "extras": {"aofield": {"res": [res, res, res]}}})
    gp, gi = gw.quad(20.0)
    meshes.append({"name": "Ground", "pos": gp, "idx": gi})
    return gw.document(meshes)


def read_manifest(d):
    with open(os.path.join(d, "manifest.json")) as f:
        return json.load(f)


def manifest_without_timing(path):
    with open(path) as f:
        m = json.load(f)
    m["settings"].pop("gl_context", None)
    for o in m["objects"]:
        o.pop("bake_seconds", None)
    return m


class Shards(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        self.scene = os.path.join(self.dir, "scene.gltf")
        gw.write(self.scene, five_objects())
        self.whole = os.path.join(self.dir, "whole")
        r = run("bake", self.scene, "-o", self.whole, "--cube", 8, "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)

    def tearDown(self):
        self.tmp.cleanup()

    def shard(self, k, n, out=None, scene=None):
        out = out or os.path.join(self.dir, "shard%d_of_%d" % (k, n))
        r = run("bake", scene or self.scene, "-o", out, "--cube", 8, "--shard", "%d/%d" % (k, n), "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        return out

    def assert_equals_whole(self, merged):
        self.assertEqual(sorted(os.listdir(merged)), sorted(os.listdir(self.whole)))
        for name in os.listdir(self.whole):
            if name != "manifest.json":
                self.assertTrue(filecmp.cmp(os.path.join(self.whole, name), os.path.join(merged, name), shallow=False))
        self.assertEqual(manifest_without_timing(os.path.join(merged, "manifest.json")),
                         manifest_without_timing(os.path.join(self.whole, "manifest.json")))

    def merge(self, *dirs, out=None):
        return run("bake", "--merge", *dirs, "-o", out or os.path.join(self.dir, "merged"))

    def test_union_of_shards_equals_whole_bake(self):
        dirs = [self.shard(k, 3) for k in (1, 2, 3)]
        counts = [len(read_manifest(d)["objects"]) for d in dirs]
        self.assertEqual(sorted(counts), [1, 2, 2])  # dealt evenly
        r = self.merge(*dirs)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("merged 3 shard(s): 5 object(s)", r.stdout)
        self.assert_equals_whole(os.path.join(self.dir, "merged"))
        # the deal is deterministic: a second run of a shard gives the same share
        again = self.shard(2, 3, os.path.join(self.dir, "again"))
        self.assertEqual(read_manifest(again)["settings"]["shard"],
                         read_manifest(dirs[1])["settings"]["shard"])

    def test_gnu_parallel(self):
        shards = os.path.join(self.dir, "shards")
        # the command docs/server.md shows
        cmd = ("parallel --halt now,fail=1 -j 2 {aofield} bake {scene} --cube 8 --quiet --shard {{}}/4 "
               "-o {shards}/{{}} ::: 1 2 3 4 && {aofield} bake --merge {shards}/* -o {merged}").format(
            aofield=AOFIELD, scene=self.scene, shards=shards, merged=os.path.join(self.dir, "merged"))
        r = subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=600)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(sorted(os.listdir(shards)), ["1", "2", "3", "4"])
        self.assert_equals_whole(os.path.join(self.dir, "merged"))

    def test_more_shards_than_objects(self):
        dirs = [self.shard(k, 7) for k in range(1, 8)]
        empty = [d for d in dirs if not read_manifest(d)["objects"]]
        self.assertEqual(len(empty), 2)
        r = self.merge(*dirs)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_equals_whole(os.path.join(self.dir, "merged"))

    def refuse(self, *dirs, expect):
        out = os.path.join(self.dir, "refused")
        r = self.merge(*dirs, out=out)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(expect, r.stderr)
        self.assertEqual(len([l for l in r.stderr.splitlines() if l.strip()]), 1, r.stderr)
        self.assertFalse(os.path.exists(out))

    def test_bad_sets_are_refused(self):
        d1, d2, d3 = (self.shard(k, 3) for k in (1, 2, 3))
        self.refuse(d1, d3, expect="missing shard 2/3")
        self.refuse(d1, d2, d2, d3, expect="are both shard 2/3")
        other = self.shard(2, 2)
        self.refuse(d1, d2, d3, other, expect="split the bake differently")
        changed = five_objects()
        changed["nodes"][0]["name"] = "Renamed"
        other_scene = os.path.join(self.dir, "other.gltf")
        gw.write(other_scene, changed)
        foreign = self.shard(3, 3, os.path.join(self.dir, "foreign"), other_scene)
        self.refuse(d1, d2, foreign, expect="different scenes")
        # per-object settings: the same objects and global settings, other resolutions or cubes
        for flags in (("--cube", 16), ("--cube", 8, "--res", "4,4,4"), ("--cube", 8, "--padding", 0.3)):
            odd = os.path.join(self.dir, "odd")
            shutil.rmtree(odd, ignore_errors=True)
            r = run("bake", self.scene, "-o", odd, *flags, "--shard", "3/3", "--quiet")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.refuse(d1, d2, odd, expect="different settings for their objects")
        self.refuse(d1, d2, d3, self.whole, expect="not a shard")
        self.refuse(d1, d2, os.path.join(self.dir, "nowhere"), expect="not a directory")
        broken = os.path.join(self.dir, "broken")
        shutil.copytree(d3, broken)
        victim = [n for n in os.listdir(broken) if n.endswith(".aofield")][0]
        with open(os.path.join(broken, victim), "r+b") as f:
            f.seek(130)
            f.write(b"\x55\x55")
        self.refuse(d1, d2, broken, expect="does not match its SHA-256")
        os.remove(os.path.join(broken, "manifest.json"))
        self.refuse(d1, d2, broken, expect="no manifest.json")

    def test_bad_flags(self):
        for bad in ("0/3", "4/3", "3", "a/b"):
            r = run("bake", self.scene, "-o", os.path.join(self.dir, "x"), "--shard", bad)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("--shard", r.stderr)
        r = run("bake", self.scene, "--merge", self.whole, "-o", os.path.join(self.dir, "x"))
        self.assertIn("--merge", r.stderr)
        self.assertNotEqual(r.returncode, 0)
        # every bake option is refused by name with --merge: it would be silently ignored
        for option in (["--lod-error", "2"], ["--decal-res", "8,8"], ["--decal-rays", "64"], ["--padding", "1"],
                       ["--threads", "2"], ["--token-file", "t"]):
            r = run("bake", "--merge", self.whole, "-o", os.path.join(self.dir, "x"), *option)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn(option[0] + " is a bake option", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "x")))


if __name__ == "__main__":
    unittest.main()
