#!/usr/bin/env python3
"""Writes the fuzzers' seed corpora (tests/fuzz/corpus/<target>/): small valid inputs made by
the project's own tools.  Usage: make_corpus.py AOFIELD_EXECUTABLE
The glTF seeds come from tests/cli/gltf_writer.py (plus a GLB, a strip, a sparse accessor, a
camera, a hierarchy with a mirrored node, a skinned and morphed triangle, and gltfpack's compressed GLB of the box and its
instanced GLB of three boxes, and draco_transcoder's GLB of the box); the .aofield, field EXR, G-buffer and AO image come
from `aofield bake`, `aofield gbuffer` and `aofield apply` on the smallest of them."""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "cli"))
import gltf_writer as gw  # noqa: E402

CORPUS = os.path.join(here, "corpus")


def out(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def glb(doc):
    """The same document as a GLB: the data URI moved into the BIN chunk."""
    import base64
    doc = json.loads(json.dumps(doc))
    uri = doc["buffers"][0].pop("uri")
    return gw.glb_bytes(doc, base64.b64decode(uri.split(",", 1)[1]))


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pos = [(x0, y0, z0), (x1, y0, z0), (x0, y1, z0), (x1, y1, z0), (x0, y0, z1), (x1, y0, z1), (x0, y1, z1), (x1, y1, z1)]
    idx = []
    for a, b, c, d in [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]:
        idx += [a, b, c, a, c, d]
    return pos, idx


def rigged():
    """A skinned, morphed triangle: two joints (one with an inverse bind matrix), weights to
    normalise, and a morph target with a node weight overriding the mesh's."""
    blob = bytearray()
    views = []

    def add(fmt, values):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": struct.calcsize("<" + fmt * len(values))})
        blob.extend(struct.pack("<" + fmt * len(values), *values))
        return len(views) - 1

    ibm = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1] + [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -1, 1]
    acc = [(add("f", [0, 0, 0, 1, 0, 0, 0, 1, 0]), 5126, 3, "VEC3"), (add("H", [0, 1, 2]), 5123, 3, "SCALAR"),
           (add("B", [0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0]), 5121, 3, "VEC4"),
           (add("f", [1, 0, 0, 0, 1, 0, 0, 0, 3, 1, 0, 0]), 5126, 3, "VEC4"),
           (add("f", ibm), 5126, 2, "MAT4"), (add("f", [0, 0, 1, 0, 0, 0, 0, 0, 0]), 5126, 3, "VEC3")]
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"name": "Root", "scale": [2, 2, 2], "children": [1, 2, 3]},
                     {"name": "Skinned", "mesh": 0, "skin": 0, "weights": [0.5], "translation": [100, 0, 0],
                      "extras": {"aofield": {"res": [2, 2, 2]}}},
                     {"name": "A", "translation": [0, 5, 0]}, {"name": "B", "translation": [0, 0, 3]}],
           "skins": [{"joints": [2, 3], "inverseBindMatrices": 4}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 2, "WEIGHTS_0": 3}, "indices": 1,
                                       "targets": [{"POSITION": 5}]}], "weights": [0.25]}],
           "accessors": [{"bufferView": v, "componentType": c, "count": n, "type": t} for v, c, n, t in acc],
           "bufferViews": views, "buffers": [{"byteLength": len(blob)}]}
    doc["accessors"][0].update({"min": [0, 0, 0], "max": [1, 1, 0]})
    return gw.glb_bytes(doc, bytes(blob))


def main():
    aofield = sys.argv[1]
    bp, bi = box((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5))
    gp, gi = gw.quad(2.0)
    cam = {"name": "Cam", "camera": 0, "translation": [0, 1.5, 3]}
    small = gw.document([{"name": "Crate", "pos": bp, "idx": bi, "extras": {"aofield": {"res": [2, 2, 2], "padding": 0.25}}},
                         {"name": "Ground", "pos": gp, "idx": gi}], extra_nodes=[cam])
    small["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01, "zfar": 100}}]
    out("fuzz_scene", "box.gltf", json.dumps(small, separators=(",", ":")).encode())
    out("fuzz_scene", "box.glb", glb(small))
    # Hostile buffer URIs: a device that never ends, and a path out of the scene's folder.
    for name, uri in (("buffer-uri-dev-zero.gltf", "/dev/zero"), ("buffer-uri-dotdot.gltf", "../../../../../../etc/hostname")):
        doc = json.loads(json.dumps(small))
        doc["buffers"][0]["uri"] = uri
        out("fuzz_scene", name, json.dumps(doc).encode())
    # A hierarchy: a mirrored child, a decal request, a string-encoded extras entry.
    tree = gw.document([{"name": "Pole", "pos": bp, "idx": bi,
                         "extras": {"aofield": "{\"res\":[1,4,1]}", "aodecal": {"res": [4, 4], "plane": "auto"}},
                         "node": {"scale": [-1, 2, 1], "rotation": [0, 0.7071068, 0, 0.7071068]}}])
    tree["nodes"].append({"name": "Root", "children": [0], "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1]})
    tree["scenes"] = [{"nodes": [1]}]
    out("fuzz_scene", "tree.gltf", json.dumps(tree, separators=(",", ":")).encode())
    # A triangle strip without indices, with a sparse accessor overriding one vertex.
    strip = gw.document([{"name": "Strip", "pos": [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)], "idx": [0, 1, 2]}])
    prim = strip["meshes"][0]["primitives"][0]
    del prim["indices"]
    prim["mode"] = 5
    strip["accessors"][0]["sparse"] = {"count": 1, "indices": {"bufferView": 1, "componentType": 5125},
                                       "values": {"bufferView": 0, "byteOffset": 0}}
    out("fuzz_scene", "strip_sparse.gltf", json.dumps(strip, separators=(",", ":")).encode())

    out("fuzz_scene", "rigged.glb", rigged())

    server_requests(glb(small), json.dumps(small, separators=(",", ":")).encode())

    # EXT_meshopt_compression with KHR_mesh_quantization, as gltfpack writes it (its fallback
    # buffer holds no data).
    if shutil.which("gltfpack"):
        with tempfile.TemporaryDirectory() as d:
            gw.write(os.path.join(d, "box.gltf"), small)
            subprocess.run(["gltfpack", "-i", os.path.join(d, "box.gltf"), "-o", os.path.join(d, "packed.glb"),
                            "-cc", "-kn", "-ke"], check=True, capture_output=True)
            with open(os.path.join(d, "packed.glb"), "rb") as f:
                out("fuzz_scene", "box-meshopt.glb", f.read())
            # Three crates drawn by one node with EXT_mesh_gpu_instancing (gltfpack -mi).
            crates = json.loads(json.dumps(small))
            crates["nodes"] += [{"mesh": 0, "translation": [x, 0, 0]} for x in (-1.5, 1.5)]
            crates["scenes"][0]["nodes"] += [len(crates["nodes"]) - 2, len(crates["nodes"]) - 1]
            gw.write(os.path.join(d, "crates.gltf"), crates)
            subprocess.run(["gltfpack", "-i", os.path.join(d, "crates.gltf"), "-o", os.path.join(d, "crates.glb"),
                            "-mi", "-ke"], check=True, capture_output=True)
            with open(os.path.join(d, "crates.glb"), "rb") as f:
                out("fuzz_scene", "crates-instanced.glb", f.read())

    # KHR_draco_mesh_compression, as Draco's own transcoder writes it.
    if shutil.which("draco_transcoder"):
        with tempfile.TemporaryDirectory() as d:
            gw.write(os.path.join(d, "box.gltf"), small)
            subprocess.run(["draco_transcoder", "-i", os.path.join(d, "box.gltf"), "-o", os.path.join(d, "draco.glb")],
                           check=True, capture_output=True)
            with open(os.path.join(d, "draco.glb"), "rb") as f:
                out("fuzz_scene", "box-draco.glb", f.read())

    with tempfile.TemporaryDirectory() as d:
        scene = os.path.join(d, "box.gltf")
        gw.write(scene, small)

        def run(*args):
            subprocess.run([aofield, *args], check=True, capture_output=True)
        run("bake", scene, "-o", os.path.join(d, "f"), "--cube", "8", "--quiet")
        run("gbuffer", scene, "--camera", "Cam", "--size", "8x6", "-o", os.path.join(d, "g.exr"))
        run("apply", scene, "--gbuffer", os.path.join(d, "g.exr"), "--fields", os.path.join(d, "f"),
            "-o", os.path.join(d, "ao.exr"))
        for name, target in (("f/Crate.aofield", "fuzz_runtime_field"), ("f/Crate.aofield.exr", "fuzz_field_exr"),
                             ("g.exr", "fuzz_gbuffer_exr"), ("ao.exr", "fuzz_gbuffer_exr")):
            with open(os.path.join(d, name), "rb") as f:
                out(target, os.path.basename(name), f.read())


def server_requests(box_glb, box_gltf):
    """fuzz_server_request: HTTP requests against the target's fixture --root (box.glb,
    sub/box.gltf, sub/ext.gltf, sub/escape.gltf, link.glb, dir.gltf/, notes.txt)."""
    def post(name, content_type, body, query=""):
        head = f"POST /v1/bakes{query} HTTP/1.1\r\nHost: localhost\r\nContent-Type: {content_type}\r\n"
        out("fuzz_server_request", name, head.encode() + f"Content-Length: {len(body)}\r\n\r\n".encode() + body)

    js = "application/json"
    post("json-box.http", js, b'{"scene":"box.glb","res":[2,2,2],"cube":8,"padding":0.25,"boundary":"max","method":"naive"}')
    post("json-objects.http", js, b'{"scene":"sub/box.gltf","objects":["Crate","Ground"]}')
    post("json-external-buffer.http", "application/json; charset=utf-8", b'{"scene":"sub/ext.gltf"}')
    post("json-escape-buffer.http", js, b'{"scene":"sub/escape.gltf"}')
    post("json-symlink-out.http", js, b'{"scene":"link.glb"}')
    post("json-dotdot.http", js, b'{"scene":"sub/../../outside/secret.glb"}')
    post("json-absolute.http", js, b'{"scene":"$ROOT/sub/box.gltf","method":"raster"}')
    post("json-absolute-out.http", js, b'{"scene":"$ROOT/../outside/secret.glb"}')
    post("json-directory.http", js, b'{"scene":"dir.gltf"}')
    post("json-extension.http", js, b'{"scene":"notes.txt"}')
    post("json-query.http", js, b'{"scene":"box.glb"}', "?res=1,1,1")
    post("upload.http", "model/gltf-binary", box_glb, "?object=Crate&res=2,3,4&cube=8&padding=0.1&boundary=none&name=crate.glb")
    post("upload-octet.http", "application/octet-stream", box_glb, "?method=raycast")
    post("upload-percent.http", "model/gltf-binary", box_glb, "?object=Cr%61te&name=a%20b+c.glb")
    post("upload-gltf-text.http", "model/gltf-binary", box_gltf)
    post("upload-external.http", "model/gltf-binary", glb_with_uri(box_glb, "ext.bin"))
    post("wrong-type.http", "text/plain", b"hello")
    for name, line in (("get-job.http", "GET /v1/bakes/0123456789abcdef0123456789abcdef"),
                       ("get-file.http", "GET /v1/bakes/0123456789abcdef0123456789abcdef/files/Crate.aofield"),
                       ("get-manifest.http", "GET /v1/bakes/abc/files/manifest.json"),
                       ("delete-job.http", "DELETE /v1/bakes/%41bc"),
                       ("list.http", "GET /v1/bakes?limit=5")):
        out("fuzz_server_request", name, f"{line} HTTP/1.1\r\nHost: localhost\r\n\r\n".encode())


def glb_with_uri(box_glb, uri):
    """The GLB with its buffer pointing at a file instead of the BIN chunk."""
    (json_len,) = struct.unpack_from("<I", box_glb, 12)
    doc = json.loads(box_glb[20:20 + json_len])
    doc["buffers"][0]["uri"] = uri
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    return struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(js)) + struct.pack("<I4s", len(js), b"JSON") + js


if __name__ == "__main__":
    main()
