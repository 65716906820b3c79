"""What a bake server must survive: a cancelled bake, kill -9 in the middle of a bake, and a
corrupted cache entry.  Nothing is lost, nothing partial or corrupt is ever served."""
import filecmp
import glob
import hashlib
import json
import os
import subprocess
import tempfile
import time
import unittest

import gltf_writer as gw
from server_harness import AOFIELD, Server


def run(*args):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=600)


def cache_entries(data):
    return sorted(os.path.basename(p) for p in glob.glob(os.path.join(data, "cache", "??", "*")))


def staged(data):
    return glob.glob(os.path.join(data, "cache", ".staging", "*"))


class Recovery(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        self.root = os.path.join(self.dir, "root")
        os.makedirs(self.root)
        gw.write(os.path.join(self.root, "big.gltf"), gw.sphere_scene(res=(24, 24, 24)))
        gw.write(os.path.join(self.root, "mid.gltf"), gw.sphere_scene(res=(16, 16, 16)))
        gw.write(os.path.join(self.root, "small.gltf"), gw.sphere_scene(res=(5, 5, 5)))
        gw.write(os.path.join(self.root, "tiny.gltf"), gw.sphere_scene(res=(4, 4, 4)))
        self.data = os.path.join(self.dir, "data")
        self.servers = []

    def tearDown(self):
        for s in self.servers:
            s.stop()
        self.tmp.cleanup()

    def server(self, **kw):
        s = Server(self.data, root=self.root, log_dir=os.path.join(self.dir, "logs"), **kw)
        self.servers.append(s)
        return s.start()

    def wait_running(self, srv, job_id):
        deadline = time.time() + 120
        while time.time() < deadline:
            job = srv.call("GET", "/v1/bakes/" + job_id)[1]
            if job["state"] == "running" and job["progress"]["voxels_done"] > 0:
                return job
            self.assertIn(job["state"], ("queued", "running"), job)
            time.sleep(0.05)
        self.fail("the job never started")

    def download_all(self, srv, job, out):
        os.makedirs(out, exist_ok=True)
        for f in job["files"]:
            status, _, data = srv.request("GET", "/v1/bakes/%s/files/%s" % (job["id"], f["name"]))
            self.assertEqual(status, 200, data)
            self.assertEqual(hashlib.sha256(data).hexdigest(), f["sha256"])
            with open(os.path.join(out, f["name"]), "wb") as fh:
                fh.write(data)

    def assert_baked_as_locally(self, srv, job, scene, cube):
        """The job's fields, downloaded, are the bytes a local bake of the scene writes."""
        out = os.path.join(self.dir, "after")
        self.download_all(srv, job, out)
        local = os.path.join(self.dir, "local")
        r = run("bake", os.path.join(self.root, scene), "-o", local, "--cube", cube, "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("Sphere.aofield", "Sphere.aofield.exr"):
            self.assertTrue(filecmp.cmp(os.path.join(local, name), os.path.join(out, name), shallow=False))

    def test_cancel_mid_bake(self):
        srv = self.server()
        status, job = srv.call("POST", "/v1/bakes", {"scene": "big.gltf", "cube": 32})
        self.assertEqual(status, 202)
        job = self.wait_running(srv, job["id"])
        self.assertIsNotNone(job["eta_seconds"])
        t = time.time()
        status, cancelled = srv.call("DELETE", "/v1/bakes/" + job["id"])
        self.assertEqual((status, cancelled["state"]), (200, "cancelled"))
        while srv.metrics()["aofield_workers_busy"] > 0:
            time.sleep(0.02)
        stopped = time.time() - t
        print("\ncancel: the worker stopped %.3f s after DELETE" % stopped)
        self.assertLess(stopped, 1.0)
        self.assertEqual(srv.call("GET", "/v1/bakes/" + job["id"])[1]["state"], "cancelled")
        self.assertEqual(srv.call("GET", "/v1/bakes/%s/files/Sphere.aofield" % job["id"])[0], 409)
        self.assertEqual(cache_entries(self.data), [])  # nothing partial
        self.assertEqual(staged(self.data), [])
        self.assertEqual(srv.metrics()['aofield_bakes_total{result="cancelled"}'], 1)
        status, small = srv.call("POST", "/v1/bakes", {"scene": "tiny.gltf", "cube": 8})
        self.assertEqual(srv.wait(small["id"])["state"], "done")

    def test_kill9_mid_bake_then_restart(self):
        srv = self.server()
        status, done_before = srv.call("POST", "/v1/bakes", {"scene": "small.gltf", "cube": 8})
        done_before = srv.wait(done_before["id"])
        self.assertEqual(done_before["state"], "done")
        status, interrupted = srv.call("POST", "/v1/bakes", {"scene": "mid.gltf", "cube": 32})
        status, waiting = srv.call("POST", "/v1/bakes", {"scene": "tiny.gltf", "cube": 8})
        self.assertEqual(status, 202)
        self.wait_running(srv, interrupted["id"])
        srv.kill9()

        # what is on disk right after the crash: one finished entry, perhaps a staged half
        self.assertEqual(len(cache_entries(self.data)), 1)
        srv = self.server()
        self.assertEqual(staged(self.data), [])  # cleared on start, never served
        with open(os.path.join(self.data, "journal.jsonl")) as f:
            compacted = [json.loads(line)["id"] for line in f.readlines()[:3]]
        self.assertEqual(sorted(compacted), sorted(j["id"] for j in (done_before, interrupted, waiting)))
        job = srv.call("GET", "/v1/bakes/" + interrupted["id"])[1]
        self.assertIn(job["state"], ("queued", "running"))
        self.assertIn("restart", job["note"])
        self.assertIn(srv.call("GET", "/v1/bakes/" + waiting["id"])[1]["state"], ("queued", "running", "done"))
        self.download_all(srv, srv.call("GET", "/v1/bakes/" + done_before["id"])[1], os.path.join(self.dir, "before"))

        for j in (interrupted, waiting):
            final = srv.wait(j["id"])
            self.assertEqual(final["state"], "done", final)
        final = srv.call("GET", "/v1/bakes/" + interrupted["id"])[1]
        self.assertEqual(final["runs"], 2)
        self.assert_baked_as_locally(srv, final, "mid.gltf", 32)

    def test_a_journal_from_an_earlier_build_resumes_with_this_builds_keys(self):
        """After an upgrade that changes bake keys (kFieldBakeRevision, the format), the
        server starts, and unfinished jobs bake as this build bakes them."""
        srv = self.server()
        status, interrupted = srv.call("POST", "/v1/bakes", {"scene": "mid.gltf", "cube": 32})
        status, waiting = srv.call("POST", "/v1/bakes", {"scene": "tiny.gltf", "cube": 8})
        self.wait_running(srv, interrupted["id"])
        srv.kill9()
        path = os.path.join(self.data, "journal.jsonl")
        with open(path) as f:
            lines = [json.loads(line) for line in f if line.strip()]
        changed = 0
        for record in lines:
            for o in record.get("job", {}).get("objects", []):
                o["key"] = "0" * 63 + str(changed % 10)  # what an earlier build computed
                changed += 1
        self.assertGreater(changed, 0)
        with open(path, "w") as f:
            f.writelines(json.dumps(r) + "\n" for r in lines)
        for _ in range(2):  # and again after the journal was compacted with the new keys
            srv = self.server()
            for j in (interrupted, waiting):
                self.assertEqual(srv.wait(j["id"])["state"], "done")
            srv.stop()
        srv = self.server()
        final = srv.call("GET", "/v1/bakes/" + interrupted["id"])[1]
        self.assert_baked_as_locally(srv, final, "mid.gltf", 32)

    def test_corrupt_cache_entry_is_detected_dropped_and_rebaked(self):
        srv = self.server()
        status, job = srv.call("POST", "/v1/bakes", {"scene": "tiny.gltf", "cube": 8})
        job = srv.wait(job["id"])
        fields = lambda job: {f["name"]: f["sha256"] for f in job["files"] if f["role"] != "manifest"}
        good = fields(job)
        (key,) = cache_entries(self.data)
        victim = os.path.join(self.data, "cache", key[:2], key, "field.aofield")
        with open(victim, "r+b") as f:  # same size, one byte changed
            f.seek(200)
            b = f.read(1)
            f.seek(200)
            f.write(bytes([b[0] ^ 0xFF]))
        status, body = srv.call("GET", "/v1/bakes/%s/files/Sphere.aofield" % job["id"])
        self.assertEqual(status, 503, body)
        self.assertIn("SHA-256", body["error"])
        job = srv.wait(job["id"])
        self.assertEqual(job["state"], "done")
        self.assertEqual(fields(job), good)  # the manifest differs in bake_seconds
        self.download_all(srv, job, os.path.join(self.dir, "rebaked"))
        self.assertEqual(srv.metrics()["aofield_cache_corrupt_total"], 1)

        # Corrupted while the server is down: found when the next job looks it up.
        srv.stop()
        with open(victim, "r+b") as f:
            f.truncate(100)
        srv = self.server()
        status, again = srv.call("POST", "/v1/bakes", {"scene": "tiny.gltf", "cube": 8})
        self.assertEqual(status, 202, again)  # not served from the broken entry
        again = srv.wait(again["id"])
        self.assertEqual(fields(again), good)
        self.assertEqual(srv.metrics()["aofield_cache_corrupt_total"], 1)

    def test_the_client_waits_out_a_full_queue_and_a_corrupt_entry(self):
        """`bake --server` rides out what the server answers as temporary: a queue that others'
        jobs fill for longer than its retries last, and a cached field found corrupt while it
        downloads (the server bakes it again)."""
        srv = self.server(extra=["--max-queue", "1"])
        status, other = srv.call("POST", "/v1/bakes", {"scene": "big.gltf", "cube": 32})
        self.assertEqual(status, 202)
        self.wait_running(srv, other["id"])
        out = os.path.join(self.dir, "out")
        scene = os.path.join(self.root, "small.gltf")
        r = run("bake", "--server", srv.url, scene, "-o", out, "--cube", 8, "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(srv.call("GET", "/v1/bakes/" + other["id"])[1]["state"], "done")

        def settings(k):
            with open(os.path.join(self.data, "cache", k[:2], k, "entry.json")) as f:
                return json.load(f)["settings"]
        key = [k for k in cache_entries(self.data) if settings(k)["res"] == [5, 5, 5]][0]
        victim = os.path.join(self.data, "cache", key[:2], key, "field.aofield")
        stat = os.stat(victim)
        with open(victim, "r+b") as f:  # one byte, same size and mtime: found when served
            f.seek(200)
            b = f.read(1)
            f.seek(200)
            f.write(bytes([b[0] ^ 0xFF]))
        os.utime(victim, ns=(stat.st_atime_ns, stat.st_mtime_ns))
        again = os.path.join(self.dir, "again")
        r = run("bake", "--server", srv.url, scene, "-o", again, "--cube", 8, "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("Sphere.aofield", "Sphere.aofield.exr"):
            self.assertTrue(filecmp.cmp(os.path.join(out, name), os.path.join(again, name), shallow=False))
        self.assertEqual(srv.metrics()["aofield_cache_corrupt_total"], 1)

    def test_sigterm_keeps_unfinished_jobs(self):
        srv = self.server()
        status, job = srv.call("POST", "/v1/bakes", {"scene": "mid.gltf", "cube": 32})
        self.wait_running(srv, job["id"])
        t = time.time()
        srv.stop()
        self.assertLess(time.time() - t, 5)
        srv = self.server()
        self.assertEqual(srv.wait(job["id"])["state"], "done")


if __name__ == "__main__":
    unittest.main()
