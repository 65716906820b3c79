"""aofield serve through its HTTP API and aofield bake --server: end to end against a local
bake, the cache, bad requests and limits, bearer tokens.  Every test starts its own server
on an ephemeral loopback port and stops it."""
import filecmp
import hashlib
import json
import os
import shutil
import socket
import subprocess
import tempfile
import time
import unittest

import gltf_writer as gw
from server_harness import AOFIELD, Server, glb_from_gltf, open_slow_upload, upload_path


def run(*args, **kw):
    return subprocess.run([AOFIELD, *map(str, args)], capture_output=True, text=True, timeout=600, **kw)


def two_objects(radius=1.0, res=(6, 6, 6), box_res=(5, 4, 5)):
    pos, idx = gw.uv_sphere(radius, (0.0, 2.0, 0.0), nu=24, nv=12)
    bp = [(x, y, z) for x in (-0.5, 0.5) for y in (0.0, 1.0) for z in (-0.5, 0.5)]
    bi = [0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3]
    gp, gi = gw.quad()
    return gw.document([
        {"name": "Sphere", "pos": pos, "idx": idx, "extras": {"aofield": {"res": list(res), "padding": 1.0}}},
        {"name": "Crate", "pos": bp, "idx": bi, "extras": {"aofield": {"res": list(box_res)}},
         "node": {"translation": [3.0, 0.0, 0.0]}},
        {"name": "Ground", "pos": gp, "idx": gi}])


def manifest_without_timing(path):
    with open(path) as f:
        m = json.load(f)
    m["settings"].pop("gl_context", None)
    for o in m["objects"]:
        o.pop("bake_seconds", None)
    return m


class ServerTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name
        self.servers = []

    def tearDown(self):
        for s in self.servers:
            s.stop()
        self.tmp.cleanup()

    def server(self, name="data", **kw):
        s = Server(os.path.join(self.dir, name), **kw)
        self.servers.append(s)
        return s.start()

    def scene(self, doc, name="scene.gltf", where=None):
        path = os.path.join(where or self.dir, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        gw.write(path, doc)
        return path

    def assert_same_bake(self, a, b):
        self.assertEqual(sorted(os.listdir(a)), sorted(os.listdir(b)))
        for name in os.listdir(a):
            if name != "manifest.json":
                self.assertTrue(filecmp.cmp(os.path.join(a, name), os.path.join(b, name), shallow=False), name)
        self.assertEqual(manifest_without_timing(os.path.join(a, "manifest.json")),
                         manifest_without_timing(os.path.join(b, "manifest.json")))


class EndToEnd(ServerTest):
    def test_client_writes_what_a_local_bake_writes(self):
        scene = self.scene(two_objects())
        local = os.path.join(self.dir, "local")
        r = run("bake", scene, "-o", local, "--cube", 8, "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        srv = self.server(workers=2)
        remote = os.path.join(self.dir, "remote")
        r = run("bake", "--server", srv.url, scene, "-o", remote, "--cube", 8, "--json")
        self.assertEqual(r.returncode, 0, r.stderr + srv.log())
        self.assertNotIn("\r", r.stderr)  # no progress bar when stderr is not a terminal
        summary = json.loads(r.stdout)
        self.assertEqual(summary["from_cache"], 0)
        self.assert_same_bake(local, remote)
        self.assertEqual(sorted(os.listdir(remote)),
                         ["Crate.aofield", "Crate.aofield.exr", "Sphere.aofield", "Sphere.aofield.exr", "manifest.json"])

        # Again, and from another scene file holding the same objects elsewhere in the world:
        # object space is what counts, so everything comes from the cache.
        again = os.path.join(self.dir, "again")
        r = run("bake", "--server", srv.url, scene, "-o", again, "--cube", 8, "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout)["from_cache"], 2)
        self.assert_same_bake(local, again)
        moved = two_objects()
        moved["nodes"][1]["translation"] = [-7.0, 1.0, 2.0]
        other = self.scene(moved, "moved.gltf", os.path.join(self.dir, "elsewhere"))
        out = os.path.join(self.dir, "moved_out")
        r = run("bake", "--server", srv.url, other, "-o", out, "--cube", 8, "--json")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout)["from_cache"], 2)
        for name in ("Crate.aofield", "Crate.aofield.exr", "Sphere.aofield", "Sphere.aofield.exr"):
            self.assertTrue(filecmp.cmp(os.path.join(local, name), os.path.join(out, name), shallow=False), name)
        m = srv.metrics()
        self.assertEqual(m['aofield_bakes_total{result="done"}'], 2)  # never baked twice
        self.assertEqual(m["aofield_cache_hits_total"], 4)

        # The same share of objects as a local --shard bake, through the server.
        shard_local = os.path.join(self.dir, "shard_local")
        shard_remote = os.path.join(self.dir, "shard_remote")
        self.assertEqual(run("bake", scene, "-o", shard_local, "--cube", 8, "--shard", "2/2", "--quiet").returncode, 0)
        r = run("bake", "--server", srv.url, scene, "-o", shard_remote, "--cube", 8, "--shard", "2/2", "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_same_bake(shard_local, shard_remote)

    def test_the_lod_error_travels_to_the_server(self):
        scene = self.scene(two_objects())
        srv = self.server(workers=1)
        for lod in ("0", "3"):
            local = os.path.join(self.dir, "local" + lod)
            remote = os.path.join(self.dir, "remote" + lod)
            r = run("bake", scene, "-o", local, "--cube", 8, "--lod-error", lod, "--quiet")
            self.assertEqual(r.returncode, 0, r.stderr)
            r = run("bake", "--server", srv.url, scene, "-o", remote, "--cube", 8, "--lod-error", lod, "--quiet")
            self.assertEqual(r.returncode, 0, r.stderr + srv.log())
            self.assert_same_bake(local, remote)
            with open(os.path.join(remote, "manifest.json")) as f:
                self.assertEqual(json.load(f)["settings"]["lod_error_texels"], float(lod))
        code, job = srv.call("POST", "/v1/bakes", {"scene": "scene.gltf", "lod_error": 8.5})
        self.assertEqual(code, 400)
        self.assertIn("lod_error", job["error"])

    def test_submit_poll_download_by_path(self):
        root = os.path.join(self.dir, "root")
        scene = self.scene(gw.sphere_scene(res=(6, 6, 6)), "scenes/ball.gltf", root)
        srv = self.server(root=root)
        status, job = srv.call("POST", "/v1/bakes", {"scene": "scenes/ball.gltf", "cube": 8})
        self.assertEqual(status, 202, job)
        self.assertEqual(job["state"], "queued")
        self.assertEqual(job["progress"]["voxels_total"], 216)
        job = srv.wait(job["id"])
        self.assertEqual(job["state"], "done", job)
        self.assertEqual(job["progress"]["voxels_done"], 216)
        self.assertEqual(job["eta_seconds"], 0)
        self.assertEqual(set(job["timings"]), {"queued", "load", "bake", "write"})
        self.assertGreater(job["timings"]["bake"], 0)
        self.assertFalse(job["cached"])
        names = {f["name"]: f for f in job["files"]}
        self.assertEqual(set(names), {"Sphere.aofield", "Sphere.aofield.exr", "manifest.json"})
        out = os.path.join(self.dir, "downloaded")
        os.makedirs(out)
        for name, f in names.items():
            status, headers, data = srv.request("GET", "/v1/bakes/%s/files/%s" % (job["id"], name))
            self.assertEqual(status, 200)
            self.assertEqual(hashlib.sha256(data).hexdigest(), f["sha256"])
            self.assertEqual(len(data), f["size"])
            with open(os.path.join(out, name), "wb") as fh:
                fh.write(data)
        local = os.path.join(self.dir, "local")
        self.assertEqual(run("bake", scene, "-o", local, "--cube", 8, "--quiet").returncode, 0)
        for name in ("Sphere.aofield", "Sphere.aofield.exr"):
            self.assertTrue(filecmp.cmp(os.path.join(local, name), os.path.join(out, name), shallow=False))
        with open(os.path.join(out, "manifest.json")) as f:
            m = json.load(f)
        self.assertEqual(m["input"]["file"], "scenes/ball.gltf")
        self.assertEqual(m["objects"][0]["sha256"]["Sphere.aofield"], names["Sphere.aofield"]["sha256"])

        # An identical request is answered from the cache at once.
        t = time.time()
        status, cached = srv.call("POST", "/v1/bakes", {"scene": "scenes/ball.gltf", "cube": 8})
        self.assertEqual(status, 200, cached)
        self.assertLess(time.time() - t, 5)
        self.assertEqual(cached["state"], "done")
        self.assertTrue(cached["cached"])
        self.assertNotEqual(cached["id"], job["id"])
        self.assertEqual({f["name"]: f["sha256"] for f in cached["files"] if f["name"] != "manifest.json"},
                         {n: f["sha256"] for n, f in names.items() if n != "manifest.json"})

        status, health = srv.call("GET", "/v1/health")
        self.assertEqual((status, health["status"]), (200, "ok"))
        status, listing = srv.call("GET", "/v1/bakes")
        self.assertEqual([j["id"] for j in listing["jobs"]], [cached["id"], job["id"]])
        status, _, text = srv.request("GET", "/metrics")
        text = text.decode()
        for name, kind in (("aofield_queue_depth", "gauge"), ("aofield_jobs", "gauge"),
                           ("aofield_voxels_per_second", "gauge"), ("aofield_cache_hits_total", "counter"),
                           ("aofield_cache_misses_total", "counter")):
            self.assertIn("# HELP %s " % name, text)
            self.assertIn("# TYPE %s %s\n" % (name, kind), text)
        self.assertIn('aofield_jobs{state="done"} 2\n', text)

    def test_progress_bar_on_a_terminal(self):
        import pty
        scene = self.scene(gw.sphere_scene(res=(6, 6, 6)))
        srv = self.server()
        master, slave = pty.openpty()
        try:
            p = subprocess.Popen([AOFIELD, "bake", "--server", srv.url, scene, "-o", os.path.join(self.dir, "o"),
                                  "--cube", "8"], stdout=subprocess.DEVNULL, stderr=slave)
            os.close(slave)
            slave = None
            seen = b""
            while True:
                try:
                    chunk = os.read(master, 4096)
                except OSError:  # the terminal closed
                    break
                if not chunk:
                    break
                seen += chunk
            self.assertEqual(p.wait(timeout=120), 0, seen)
        finally:
            if slave is not None:
                os.close(slave)
            os.close(master)
        self.assertIn(b"\r[", seen)
        self.assertIn(b"216/216 voxels", seen)

    def test_upload_api(self):
        srv = self.server()
        glb = glb_from_gltf(gw.sphere_scene(res=(5, 5, 5)))
        status, job = srv.call("POST", upload_path(cube=8, name="ball.glb"), raw=glb, content_type="model/gltf-binary")
        self.assertEqual(status, 202, job)
        job = srv.wait(job["id"])
        self.assertEqual(job["state"], "done")
        self.assertEqual(job["scene"], "ball.glb")
        status, again = srv.call("POST", upload_path(cube=8), raw=glb, content_type="application/octet-stream")
        self.assertEqual(status, 200, again)
        self.assertTrue(again["cached"])


class BadRequests(ServerTest):
    def test_each_limit_and_malformed_case(self):
        root = os.path.join(self.dir, "root")
        self.scene(gw.sphere_scene(res=(6, 6, 6)), "ok.gltf", root)
        self.scene(gw.sphere_scene(res=(10, 10, 10)), "slow.gltf", root)
        self.scene(gw.sphere_scene(res=(9, 9, 9)), "slow2.gltf", root)
        outside = self.scene(gw.sphere_scene(), "outside.gltf", os.path.join(self.dir, "elsewhere"))
        os.symlink(outside, os.path.join(root, "escape.gltf"))
        os.symlink(os.path.dirname(outside), os.path.join(root, "linkdir"))
        doc = gw.sphere_scene()
        with open(os.path.join(self.dir, "elsewhere", "secret.bin"), "wb") as f:
            f.write(b"\0" * 64)
        doc["buffers"][0]["uri"] = "../elsewhere/secret.bin"
        self.scene(doc, "leaky.gltf", root)
        srv = self.server(root=root, extra=["--max-body", "64K", "--max-job-voxels", "1000", "--max-queue", "1",
                                            "--max-uploads", "1"])

        def refused(expect, method, path, obj=None, raw=None, content_type="application/json", contains=None):
            status, body = srv.call(method, path, obj, raw=raw, content_type=content_type)
            self.assertEqual(status, expect, (path, obj, body))
            self.assertIsInstance(body, dict, body)
            self.assertIsInstance(body.get("error"), str)
            if contains:
                self.assertIn(contains, body["error"])
            return body["error"]

        post = lambda expect, obj, **kw: refused(expect, "POST", "/v1/bakes", obj, **kw)
        # malformed JSON, wrong types, unknown fields
        post(400, None, raw="{not json", contains="not valid JSON")
        post(400, None, raw="[1, 2]", contains="JSON object")
        post(400, {"objects": ["Sphere"]}, contains="'scene' is required")
        post(400, {"scene": 7}, contains="'scene' must be a string")
        post(400, {"scene": "ok.gltf", "res": "6,6,6"}, contains="'res'")
        post(400, {"scene": "ok.gltf", "res": [6, 6]}, contains="'res'")
        post(400, {"scene": "ok.gltf", "cube": "8"}, contains="'cube' must be an integer")
        post(400, {"scene": "ok.gltf", "cube": 2}, contains="'cube' must be in")
        post(400, {"scene": "ok.gltf", "padding": -1}, contains="'padding'")
        post(400, {"scene": "ok.gltf", "boundary": "soft"}, contains="'boundary'")
        post(400, {"scene": "ok.gltf", "objects": "Sphere"}, contains="'objects'")
        post(400, {"scene": "ok.gltf", "colour": "red"}, contains="unknown field 'colour'")
        post(400, {"scene": "ok.gltf", "objects": ["Nope"]}, contains="no node named 'Nope'")
        # paths: traversal, absolute, symlinks, missing, external buffers
        post(403, {"scene": "../elsewhere/outside.gltf"}, contains="'..'")
        post(403, {"scene": "sub/../../elsewhere/outside.gltf"}, contains="'..'")
        post(403, {"scene": "../../../../../../etc/passwd"}, contains="'..'")
        post(403, {"scene": outside}, contains="outside")
        post(403, {"scene": "/etc/passwd"}, contains="outside")
        post(403, {"scene": "escape.gltf"}, contains="symlink")
        post(403, {"scene": "linkdir/outside.gltf"}, contains="symlink")
        post(403, {"scene": "leaky.gltf"}, contains="outside")
        post(404, {"scene": "missing.gltf"}, contains="not found")
        post(400, {"scene": "notes.txt"}, contains=".glb or .gltf")
        # limits: body size, voxels per job, content type, uploads
        post(413, None, raw="x" * 70000, content_type="model/gltf-binary", contains="--max-body")
        post(413, {"scene": "ok.gltf", "objects": ["Sphere"] * 9000}, contains="--max-body")
        post(422, {"scene": "ok.gltf", "res": [11, 10, 10]}, contains="--max-job-voxels")
        post(422, {"scene": "ok.gltf", "res": [8, 8, 8], "cube": 64}, contains="2048 counted at cube 32")
        post(415, None, raw="scene=ok.gltf", content_type="application/x-www-form-urlencoded", contains="Content-Type")
        refused(400, "POST", upload_path(cube=8), raw=b"not a glb at all", content_type="model/gltf-binary",
                contains="not a GLB")
        external = glb_from_gltf(gw.sphere_scene())
        leaky_doc = gw.sphere_scene()
        leaky_doc["buffers"].append({"uri": "/etc/passwd", "byteLength": 10})
        refused(400, "POST", upload_path(), raw=glb_from_gltf(leaky_doc), content_type="model/gltf-binary",
                contains="embed")
        refused(400, "POST", upload_path(colour="red"), raw=external, content_type="model/gltf-binary",
                contains="unknown query parameter")
        refused(400, "POST", upload_path(res=(4, 4)), raw=external, content_type="model/gltf-binary", contains="'res'")
        refused(400, "POST", "/v1/bakes?cube=8", {"scene": "ok.gltf"}, contains="query parameters")
        plain = gw.sphere_scene()
        for n in plain["nodes"]:
            n.pop("extras", None)
        refused(400, "POST", upload_path(), raw=glb_from_gltf(plain), content_type="model/gltf-binary")
        # bytes that are not UTF-8 (percent-decoded): a JSON refusal, and nothing left behind (the
        # queue below still takes its one job)
        glb = "model/gltf-binary"
        refused(400, "POST", "/v1/bakes?name=%FF.glb", raw=external, content_type=glb, contains="UTF-8")
        refused(400, "POST", "/v1/bakes?object=Sphere%C3", raw=external, content_type=glb, contains="UTF-8")
        refused(400, "POST", "/v1/bakes?%FF=1", raw=external, content_type=glb, contains="unknown query parameter")
        slow = open_slow_upload(srv.port)
        try:
            deadline = time.time() + 10
            while srv.metrics()["aofield_uploads_in_flight"] < 1:
                self.assertLess(time.time(), deadline)
                time.sleep(0.02)
            refused(429, "POST", upload_path(), raw=external, content_type="model/gltf-binary",
                    contains="--max-uploads")
        finally:
            slow.close()
        # the queue: one job queued or running at a time
        status, first = srv.call("POST", "/v1/bakes", {"scene": "slow.gltf", "cube": 32})
        self.assertEqual(status, 202, first)
        post(429, {"scene": "slow2.gltf", "cube": 32}, contains="--max-queue")
        self.assertEqual(srv.call("DELETE", "/v1/bakes/" + first["id"])[0], 200)
        # unknown ids and endpoints, files of unfinished jobs, cancelling finished ones
        refused(404, "GET", "/v1/bakes/0123456789abcdef0123456789abcdef", contains="no job")
        refused(404, "GET", "/v1/nothing-here", contains="no such endpoint")
        refused(404, "GET", "/v1/bakes/%FF%FE", contains="no job")
        refused(404, "GET", "/v1/nothing-%FF", contains="no such endpoint")
        refused(409, "GET", "/v1/bakes/%s/files/Sphere.aofield" % first["id"], contains="cancelled")
        refused(409, "DELETE", "/v1/bakes/" + first["id"], contains="already cancelled")

        # still serving: a good job goes through
        status, job = srv.call("POST", "/v1/bakes", {"scene": "ok.gltf", "cube": 8})
        self.assertEqual(status, 202, job)
        self.assertEqual(srv.wait(job["id"])["state"], "done")
        refused(404, "GET", "/v1/bakes/%s/files/nope.bin" % job["id"], contains="no file")
        self.assertEqual(srv.call("GET", "/v1/health")[0], 200)
        self.assertIsNotNone(srv.proc.poll() is None)
        # no refused upload was kept: only path jobs ran here
        self.assertEqual(os.listdir(os.path.join(self.dir, "data", "uploads")), [])

    def test_no_root_means_uploads_only(self):
        srv = self.server()
        status, body = srv.call("POST", "/v1/bakes", {"scene": "a.gltf"})
        self.assertEqual(status, 403, body)
        self.assertIn("no --root", body["error"])


class Access(ServerTest):
    def test_non_loopback_needs_a_token(self):
        r = run("serve", "--listen", "0.0.0.0:0", "--data", os.path.join(self.dir, "d"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--token-file", r.stderr)
        self.assertIn("other machines", r.stderr)
        for bad in ("8765", "example.com:80", "127.0.0.1:99999"):
            r = run("serve", "--listen", bad, "--data", os.path.join(self.dir, "d"))
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("--listen", r.stderr)
        # limits that would leave the server nothing to answer with (--keep-jobs 0 forgot a
        # job while its answer was being written)
        for option in ("--keep-jobs", "--max-queue", "--max-job-voxels", "--max-job-objects"):
            r = run("serve", option, "0", "--data", os.path.join(self.dir, "d"))
            self.assertNotEqual(r.returncode, 0)
            self.assertIn(option, r.stderr)

    def test_bearer_token(self):
        token_file = os.path.join(self.dir, "token")
        with open(token_file, "w") as f:
            f.write("correct-horse-battery\n")
        wrong_file = os.path.join(self.dir, "wrong")
        with open(wrong_file, "w") as f:
            f.write("wrong\n")
        srv = self.server(extra=["--token-file", token_file])
        status, body = srv.call("GET", "/v1/bakes")
        self.assertEqual(status, 401, body)
        self.assertIn("bearer token", body["error"])
        self.assertEqual(srv.call("GET", "/metrics", headers={"Authorization": "Bearer wrong"})[0], 401)
        self.assertEqual(srv.call("GET", "/v1/bakes", headers={"Authorization": "Bearer correct-horse-battery"})[0], 200)
        self.assertEqual(srv.call("GET", "/v1/health")[0], 200)
        glb = glb_from_gltf(gw.sphere_scene(res=(4, 4, 4)))
        status, body = srv.call("POST", upload_path(), raw=glb, content_type="model/gltf-binary")
        self.assertEqual(status, 401, body)
        scene = self.scene(gw.sphere_scene(res=(4, 4, 4)))
        out = os.path.join(self.dir, "out")
        r = run("bake", "--server", srv.url, scene, "-o", out, "--cube", 8)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("401", r.stderr)
        self.assertFalse(os.path.exists(out))
        r = run("bake", "--server", srv.url, "--token-file", wrong_file, scene, "-o", out, "--cube", 8)
        self.assertNotEqual(r.returncode, 0)
        r = run("bake", "--server", srv.url, "--token-file", token_file, scene, "-o", out, "--cube", 8, "--quiet")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(out, "Sphere.aofield")))

    def test_refusals_read_no_more_than_they_must(self):
        """An unauthenticated client can make the server neither buffer a body nor hold a
        thread: requests other than a submission are answered before their body is read,
        a refused submission is drained for a few seconds at most, and nothing is a 500."""
        token_file = os.path.join(self.dir, "token")
        with open(token_file, "w") as f:
            f.write("correct-horse-battery\n")
        srv = self.server(extra=["--token-file", token_file, "--max-body", "512M"])
        auth = "Authorization: Bearer correct-horse-battery\r\n"

        def answer_to(head, first_body_bytes):
            """Sends the head and part of the body; the status line of what comes back."""
            s = socket.create_connection(("127.0.0.1", srv.port), timeout=20)
            try:
                s.sendall(head.encode() + first_body_bytes)
                data = b""
                while b"\r\n\r\n" not in data:
                    chunk = s.recv(65536)
                    if not chunk:
                        break
                    data += chunk
                return data.split(b"\r\n", 1)[0].decode(), data
            finally:
                s.close()

        big = "Content-Length: %d\r\n" % (64 << 20)
        for extra, status in (("", "401"), (auth, "404")):
            line, data = answer_to("POST /v1/other HTTP/1.1\r\nHost: x\r\n" + extra + big + "\r\n", b"x" * 65536)
            self.assertIn(status, line)
            self.assertIn(b"Connection: close", data)
        line, _ = answer_to("DELETE /v1/bakes/nope HTTP/1.1\r\nHost: x\r\n" + auth + big + "\r\n", b"x" * 65536)
        self.assertIn("400", line)
        with open("/proc/%d/status" % srv.proc.pid) as f:
            peak = [int(l.split()[1]) for l in f if l.startswith("VmHWM")][0]
        self.assertLess(peak, 200 * 1024, "the server's peak resident memory, KiB")

        def answer_while_trickling(head, piece):
            """Sends the head, then `piece` every 0.2 s until an answer's head is back (30 s at
            most); that answer's status line, and how long it took."""
            s = socket.create_connection(("127.0.0.1", srv.port), timeout=30)
            s.sendall(head)
            start = time.time()
            data = b""
            s.setblocking(False)
            while time.time() - start < 30 and b"\r\n\r\n" not in data:
                try:
                    s.sendall(piece)
                except OSError:
                    pass
                time.sleep(0.2)
                try:
                    data += s.recv(65536)
                except (BlockingIOError, ConnectionResetError):
                    pass
            s.close()
            return data.split(b"\r\n", 1)[0], time.time() - start

        # A submission without the token whose body trickles in: answered within the drain's
        # few seconds while the client is still sending; the same with a declared length
        # (httplib skips an over-long body by reading it all): a terabyte trickling in,
        # without the token and with it.
        head = b"POST /v1/bakes HTTP/1.1\r\nHost: x\r\nContent-Type: model/gltf-binary\r\n"
        for extra, piece, status in ((b"Transfer-Encoding: chunked\r\n", b"1\r\nx\r\n", b" 401 "),
                                     (b"Content-Length: 1099511627776\r\n", b"x", b" 401 "),
                                     (auth.encode() + b"Content-Length: 1099511627776\r\n", b"x", b" 413 ")):
            line, seconds = answer_while_trickling(head + extra + b"\r\n", piece)
            self.assertIn(status, line, extra)
            self.assertLess(seconds, 20)

        # multipart is refused as a Content-Type, not a crash; JSON has its own small limit
        headers = {"Authorization": "Bearer correct-horse-battery"}
        status, body = srv.call("POST", "/v1/bakes", raw=b"--b\r\n\r\nx\r\n--b--\r\n", headers=headers,
                                content_type="multipart/form-data; boundary=b")
        self.assertEqual(status, 415, body)
        status, body = srv.call("POST", "/v1/bakes", {"scene": "x.gltf", "objects": ["a"] * 300000},
                                headers=headers)
        self.assertEqual(status, 413, body)
        self.assertIn("JSON request is at most", body["error"])
        self.assertEqual(srv.call("GET", "/v1/health")[0], 200)

    def test_every_connection_closes_after_its_answer(self):
        """A refusal (here a 400 from the submission's parse, and a 401) closes the connection:
        what a client sends after it is never read as another request."""
        token_file = os.path.join(self.dir, "token")
        with open(token_file, "w") as f:
            f.write("correct-horse-battery\n")
        srv = self.server(extra=["--token-file", token_file])
        auth = "Authorization: Bearer correct-horse-battery\r\n"
        for head, body in (("POST /v1/bakes HTTP/1.1\r\nHost: x\r\n" + auth +
                            "Content-Type: application/json\r\nContent-Length: 12\r\n\r\n", b'{"scene": 5}'),
                           ("POST /v1/bakes HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                            "Content-Length: 100\r\n\r\n", b"{" * 100 + b"GET /v1/health HTTP/1.1\r\n\r\n")):
            s = socket.create_connection(("127.0.0.1", srv.port), timeout=20)
            try:
                s.sendall(head.encode() + body)
                start, data = time.time(), b""
                while True:  # to the end: the server closes the connection
                    chunk = s.recv(65536)
                    if not chunk:
                        break
                    data += chunk
                    if b"\r\n\r\n" in data and b"HTTP/1.1 200" in data:
                        break
            except ConnectionResetError:
                pass
            finally:
                s.close()
            self.assertRegex(data.split(b"\r\n", 1)[0].decode(), r" (400|401) ", data)
            self.assertIn(b"Connection: close", data)
            self.assertNotIn(b"HTTP/1.1 200", data)  # the request behind it was never read
            self.assertLess(time.time() - start, 10)
        # a listing takes only a positive limit
        headers = {"Authorization": "Bearer correct-horse-battery"}
        for query in ("limit=0", "limit=-1", "limit=abc", "limit=", "foo=1", "limit=%00x"):
            status, body = srv.call("GET", "/v1/bakes?" + query, headers=headers)
            self.assertEqual(status, 400, (query, body))
            self.assertTrue(body["error"].endswith(("'", "limit)")), body)  # whole, whatever it quotes
        for query in ("limit=20000", "limit=99999999999999999999"):
            self.assertEqual(srv.call("GET", "/v1/bakes?" + query, headers=headers)[0], 200, query)

    def test_a_job_that_joins_a_running_bake_is_running(self):
        root = os.path.join(self.dir, "root")
        # one object: with two, a submission between the first object's store and its task's
        # end would find it cached and join the second's queued task, rightly queued
        self.scene(gw.sphere_scene(res=(20, 20, 20)), "slow.gltf", root)
        srv = self.server(root=root)
        request = {"scene": "slow.gltf", "method": "naive", "cube": 16}
        status, first = srv.call("POST", "/v1/bakes", request)
        self.assertEqual(status, 202, first)
        srv.wait(first["id"], states=("running", "done"))
        status, second = srv.call("POST", "/v1/bakes", request)
        if status == 200:
            self.skipTest("the first bake finished before the second job was submitted")
        self.assertEqual(second["state"], "running", second)
        self.assertIn("shared", [o["source"] for o in second["objects"]])
        done = srv.wait(second["id"])
        self.assertEqual(done["state"], "done")
        self.assertEqual(done["runs"], 1)
        self.assertLess(done["timings"]["queued"], 5)

    def test_a_large_upload_refused_mid_body_is_reported_not_a_sigpipe(self):
        # Over 16 MiB, the refusal closes the connection while the client still writes: the
        # client must report the 401 (found in review: it died of the pending SIGPIPE, rc -13).
        token_file = os.path.join(self.dir, "token")
        with open(token_file, "w") as f:
            f.write("correct-horse-battery\n")
        srv = self.server(extra=["--token-file", token_file])
        pos, idx = gw.uv_sphere(1.0, (0.0, 0.0, 0.0), 900, 450)  # about 25 MB as an object GLB
        doc = gw.document([{"name": "Ball", "pos": pos, "idx": idx,
                            "extras": {"aofield": {"res": [2, 2, 2]}}}])
        scene = self.scene(doc)
        r = run("bake", "--server", srv.url, scene, "-o", os.path.join(self.dir, "out"), "--cube", 8)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("401", r.stderr)

    def test_one_server_per_data_directory(self):
        self.server()
        r = run("serve", "--listen", "127.0.0.1:0", "--data", os.path.join(self.dir, "data"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("in use by another aofield serve", r.stderr)

    def test_client_errors(self):
        scene = self.scene(gw.sphere_scene(res=(4, 4, 4)))
        out = os.path.join(self.dir, "out")
        r = run("bake", "--server", "http://127.0.0.1:1", scene, "-o", out)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("cannot reach the bake server", r.stderr)
        r = run("bake", "--server", "ftp://x", scene, "-o", out)
        self.assertIn("--server", r.stderr)
        r = run("bake", "--server", "http://127.0.0.1:1", "--threads", 2, scene, "-o", out)
        self.assertIn("--threads", r.stderr)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
