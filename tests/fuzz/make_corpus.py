#!/usr/bin/env python3
"""Writes the fuzzers' seed corpora (tests/fuzz/corpus/<target>/): small valid inputs made by
the project's own tools.  Usage: make_corpus.py AOFIELD_EXECUTABLE
The glTF seeds come from tests/cli/gltf_writer.py (plus a GLB, a strip, a sparse accessor, a
camera, a hierarchy with a mirrored node); the .aofield, field EXR, G-buffer and AO image come
from `aofield bake`, `aofield gbuffer` and `aofield apply` on the smallest of them."""
import json
import os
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
    blob = base64.b64decode(uri.split(",", 1)[1])
    blob += b"\0" * (-len(blob) % 4)
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + len(blob)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON") + js +
            struct.pack("<I4s", len(blob), b"BIN\0") + blob)


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pos = [(x0, y0, z0), (x1, y0, z0), (x0, y1, z0), (x1, y1, z0), (x0, y0, z1), (x1, y0, z1), (x0, y1, z1), (x1, y1, z1)]
    idx = []
    for a, b, c, d in [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]:
        idx += [a, b, c, a, c, d]
    return pos, idx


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


if __name__ == "__main__":
    main()
