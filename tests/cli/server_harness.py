"""A real `aofield serve` on an ephemeral loopback port for the server tests: started and
stopped (or killed) by the test, with small helpers for its HTTP API."""
import http.client
import json
import os
import re
import select
import signal
import socket
import struct
import subprocess
import time
import urllib.parse

AOFIELD = os.environ["AOFIELD"]


class Server:
    def __init__(self, data, root=None, workers=1, extra=(), log_dir=None):
        self.data, self.root, self.workers, self.extra = data, root, workers, list(extra)
        self.log_path = os.path.join(log_dir or data + ".logs", "serve.log")
        os.makedirs(os.path.dirname(self.log_path), exist_ok=True)
        self.proc = None
        self.url = None

    def command(self):
        cmd = [AOFIELD, "serve", "--listen", "127.0.0.1:0", "--data", self.data, "--workers", str(self.workers)]
        if self.root:
            cmd += ["--root", self.root]
        return cmd + [str(a) for a in self.extra]

    def start(self, timeout=60):
        log = open(self.log_path, "a")
        self.proc = subprocess.Popen(self.command(), stdout=subprocess.PIPE, stderr=log, text=True)
        log.close()
        deadline = time.time() + timeout
        line = ""
        while time.time() < deadline:
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.2)
            if ready:
                line = self.proc.stdout.readline()
                break
            if self.proc.poll() is not None:
                break
        m = re.search(r"listening on (http://[\d.]+:(\d+))", line)
        if not m:
            self.proc.kill()
            self.proc.wait()
            raise RuntimeError("aofield serve did not start: %r\n%s" % (line, self.log()))
        self.url, self.port = m.group(1), int(m.group(2))
        return self

    def log(self):
        try:
            with open(self.log_path) as f:
                return f.read()[-4000:]
        except OSError:
            return ""

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.proc:
            self.proc.stdout.close()
        self.proc = None

    def kill9(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()
        self.proc.stdout.close()
        self.proc = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    # HTTP
    def request(self, method, path, body=None, headers=None, timeout=60):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=headers or {})
            r = conn.getresponse()
            return r.status, dict(r.getheaders()), r.read()
        finally:
            conn.close()

    def call(self, method, path, obj=None, headers=None, raw=None, content_type="application/json"):
        body = raw if raw is not None else (json.dumps(obj) if obj is not None else None)
        h = dict(headers or {})
        if body is not None:
            h.setdefault("Content-Type", content_type)
        status, hdrs, data = self.request(method, path, body, h)
        try:
            parsed = json.loads(data) if data else None
        except ValueError:
            parsed = data
        return status, parsed

    def wait(self, job_id, states=("done", "failed", "cancelled"), timeout=300, headers=None):
        deadline = time.time() + timeout
        while True:
            status, job = self.call("GET", "/v1/bakes/" + job_id, headers=headers)
            assert status == 200, (status, job)
            if job["state"] in states:
                return job
            if time.time() > deadline:
                raise AssertionError("job %s stuck in %s" % (job_id, job["state"]))
            time.sleep(0.05)

    def metrics(self):
        status, _, data = self.request("GET", "/metrics")
        assert status == 200
        values = {}
        for line in data.decode().splitlines():
            if line and not line.startswith("#"):
                name, value = line.rsplit(" ", 1)
                values[name] = float(value)
        return values


def upload_path(**options):
    """/v1/bakes?... for a GLB upload; list values repeat the parameter."""
    pairs = []
    for k, v in options.items():
        for item in (v if isinstance(v, list) else [v]):
            pairs.append((k, ",".join(map(str, item)) if isinstance(item, tuple) else str(item)))
    return "/v1/bakes?" + urllib.parse.urlencode(pairs)


def glb_from_gltf(doc):
    """Packs a gltf_writer document (one data: URI buffer) into GLB bytes."""
    import base64
    doc = json.loads(json.dumps(doc))
    buf = doc["buffers"][0]
    blob = base64.b64decode(buf.pop("uri").split(",", 1)[1])
    while len(blob) % 4:
        blob += b"\0"
    buf["byteLength"] = len(blob)
    text = json.dumps(doc).encode()
    while len(text) % 4:
        text += b" "
    total = 12 + 8 + len(text) + 8 + len(blob)
    return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(text)) + b"JSON" + text +
            struct.pack("<I", len(blob)) + b"BIN\0" + blob)


def open_slow_upload(port, declared=60000, sent=100):
    """A POST whose body never finishes: it holds one upload slot until closed."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.sendall(("POST /v1/bakes HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: model/gltf-binary\r\n"
               "Content-Length: %d\r\n\r\n" % declared).encode() + b"glTF" + b"\0" * (sent - 4))
    return s
