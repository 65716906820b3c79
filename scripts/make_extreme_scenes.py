#!/usr/bin/env python3
"""Generates scenes/extreme/: small glTF 2.0 files for the stiff and extreme cases of
docs/stability.md (tests/stability/stability_bake_test.cpp bakes them).  Deterministic.

Usage:
  scripts/make_extreme_scenes.py [OUTDIR]      write OUTDIR/*.gltf (default scenes/extreme)
  scripts/make_extreme_scenes.py --check       exit 1 if scenes/extreme differs from a fresh run

Every scene is one embedded-buffer .gltf with float POSITION and uint32 indices (no normals:
flat), made with tests/cli/gltf_writer.py.  Objects that get a field carry extras.aofield.
"""
import json
import math
import os
import sys
import tempfile

top = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(top, "tests", "cli"))
import gltf_writer as gw  # noqa: E402


def box(lo, hi, inverted=False, skip_face=None):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    pos = [(x0, y0, z0), (x1, y0, z0), (x0, y1, z0), (x1, y1, z0), (x0, y0, z1), (x1, y0, z1), (x0, y1, z1), (x1, y1, z1)]
    faces = [(0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3), (0, 2, 3, 1), (4, 5, 7, 6)]
    idx = []
    for k, (a, b, c, d) in enumerate(faces):
        if k == skip_face:
            continue
        tri = [a, b, c, a, c, d]
        if inverted:
            tri = [a, c, b, a, d, c]
        idx += tri
    return pos, idx


def cylinder(radius, length, axis, sides=16):
    """Closed cylinder centred at the origin along axis 'x' or 'y'."""
    pos, idx = [], []
    for end in (-0.5 * length, 0.5 * length):
        for i in range(sides):
            a = 2 * math.pi * i / sides
            u, v = radius * math.cos(a), radius * math.sin(a)
            pos.append((end, u, v) if axis == "x" else (u, end, v))
    for i in range(sides):
        j = (i + 1) % sides
        idx += [i, j, sides + j, i, sides + j, sides + i]
    c0, c1 = len(pos), len(pos) + 1
    pos += [(-0.5 * length, 0, 0) if axis == "x" else (0, -0.5 * length, 0),
            (0.5 * length, 0, 0) if axis == "x" else (0, 0.5 * length, 0)]
    for i in range(sides):
        j = (i + 1) % sides
        idx += [c0, j, i, c1, sides + i, sides + j]
    if axis == "y":  # the (u, end, v) frame is mirrored: keep counter-clockwise outside
        idx = [v for t in range(0, len(idx), 3) for v in (idx[t], idx[t + 2], idx[t + 1])]
    return pos, idx


def field(res, padding):
    return {"aofield": {"res": list(res), "padding": padding}}


def one(name, pos, idx, res, padding, node=None, others=()):
    m = {"name": name, "pos": pos, "idx": idx, "extras": field(res, padding)}
    if node:
        m["node"] = node
    return gw.document([m, *others])


def scenes():
    out = {}
    # Voxel centres inside a closed box and exactly on its faces, edges and vertices: the box
    # [-1, 1]^3 in a field box [-2.5, 2.5]^3 at res 5 puts centres at -2, -1, 0, 1, 2.
    for tag, h in (("", 1.0), ("_shrunk", 1.0 - 1e-3), ("_grown", 1.0 + 1e-3)):
        p, i = box((-h, -h, -h), (h, h, h))
        out["closed_box%s" % tag] = one("Box", p, i, (5, 5, 5), 2.5 - h)
    # The same closed box with every triangle's winding reversed, and open (no top face).
    p, i = box((-1, -1, -1), (1, 1, 1), inverted=True)
    out["inverted_box"] = one("Box", p, i, (5, 5, 5), 1.5)
    p, i = box((-1, -1, -1), (1, 1, 1), skip_face=3)
    out["open_box"] = one("Box", p, i, (5, 5, 5), 1.5)
    # Degenerate (repeated index, collinear) and duplicate triangles added to the closed box.
    p, i = box((-1, -1, -1), (1, 1, 1))
    p = p + [(-1, -1, -1), (0, -1, -1), (1, -1, -1)]
    i = i + i[:12] + [0, 0, 1, 3, 3, 3, 8, 9, 10, 10, 9, 8, 0, 7, 0]
    out["degenerate_box"] = one("Box", p, i, (5, 5, 5), 1.5)
    # Non-manifold: two boxes sharing only an edge, plus a fin (a single quad) on that edge,
    # fitting the same [-1, 1]^3 bounds.
    a, ai = box((-1, -1, -1), (0, 0, 1))
    b, bi = box((0, 0, -1), (1, 1, 1))
    fin = [(0, 0, -1), (0, 0, 1), (-1, 1, 1), (-1, 1, -1)]
    p = a + b + fin
    i = ai + [k + 8 for k in bi] + [16, 17, 18, 16, 18, 19, 16, 18, 17, 16, 19, 18]
    out["nonmanifold"] = one("Shape", p, i, (5, 5, 5), 1.5)
    # Mirrored: an asymmetric L of two boxes under a node with scale (-1, 1, 1), and the same
    # L with its positions mirrored by hand (winding reversed so it stays outward-facing).
    l1, l1i = box((0.2, -1, -1), (1, 1, 1))
    l2, l2i = box((-1, -1, -1), (0.2, -0.4, 1))
    lp, li = l1 + l2, l1i + [k + 8 for k in l2i]
    doc = gw.document([{"name": "Mesh", "pos": lp, "idx": li, "node": {"scale": [-1, 1, 1]}}])
    doc["nodes"].append({"name": "Mirrored", "children": [0], "extras": field((6, 6, 6), 0.75)})
    doc["scenes"] = [{"nodes": [1]}]
    out["mirrored"] = doc
    mp = [(-x, y, z) for x, y, z in lp]
    mi = [v for t in range(0, len(li), 3) for v in (li[t], li[t + 2], li[t + 1])]
    out["mirrored_reference"] = one("Mirrored", mp, mi, (6, 6, 6), 0.75)
    # An object that occludes nothing anywhere: zero-area triangles only (a line), A = 0.
    p = [(-1, 0, 0), (0, 0, 0), (1, 0, 0), (0.5, 0, 0)]
    out["occludes_nothing"] = one("Line", p, [0, 1, 2, 2, 1, 3, 0, 0, 3], (4, 4, 4), 0.5)
    # Thin features, thinner than a voxel and than a cubemap texel.
    p, i = cylinder(0.01, 2.0, "y")
    out["thin_pole"] = one("Pole", p, i, (5, 8, 5), 0.99)
    p, i = cylinder(0.003, 2.0, "x")
    out["thin_wire"] = one("Wire", p, i, (8, 5, 5), 0.997)
    p, i = box((-1, -0.002, -1), (1, 0.002, 1))
    out["thin_sheet"] = one("Sheet", p, i, (6, 6, 6), 0.5)
    # Resolutions: 1 voxel thick, 1x1x1, the largest allowed on one axis, and one too many.
    p, i = box((-1, -0.1, -1), (1, 0.1, 1))
    out["slab_one_voxel"] = one("Slab", p, i, (8, 1, 8), 0.3, others=[{"name": "Ground", "pos": gw.quad(4, -0.5)[0], "idx": gw.quad(4, -0.5)[1]}])
    p, i = box((-0.5, 0, -0.5), (0.5, 1, 0.5))
    out["single_voxel"] = one("Crate", p, i, (1, 1, 1), 0.5)
    p, i = box((-8, -0.1, -0.1), (8, 0.1, 0.1))
    out["largest_res"] = one("Bar", p, i, (256, 2, 2), 0.1)
    out["too_fine"] = one("Bar", p, i, (257, 1, 1), 0.1)
    # World scales: the sphere over a plane (radius s at height 2s, ground half-size 20s).
    for s in (1e-3, 1e-1, 1.0, 1e2, 1e4):
        sp, si = gw.uv_sphere(s, (0.0, 2.0 * s, 0.0), nu=32, nv=16)
        gp, gi = gw.quad(20.0 * s)
        out["scale_%g" % s] = one("Sphere", sp, si, (12, 12, 12), 2.0 * s,
                                  others=[{"name": "Ground", "pos": gp, "idx": gi}])
    return out


def write_all(outdir):
    os.makedirs(outdir, exist_ok=True)
    for name, doc in sorted(scenes().items()):
        with open(os.path.join(outdir, name + ".gltf"), "w") as f:
            json.dump(doc, f, separators=(",", ":"), sort_keys=True)
            f.write("\n")


def main():
    default = os.path.join(top, "scenes", "extreme")
    if len(sys.argv) > 1 and sys.argv[1] == "--check":
        with tempfile.TemporaryDirectory() as d:
            write_all(d)
            bad = [n for n in sorted(os.listdir(d))
                   if not os.path.exists(os.path.join(default, n))
                   or open(os.path.join(d, n)).read() != open(os.path.join(default, n)).read()]
        if bad:
            print("make_extreme_scenes: out of date: " + ", ".join(bad))
            return 1
        print("make_extreme_scenes: scenes/extreme is up to date")
        return 0
    write_all(sys.argv[1] if len(sys.argv) > 1 else default)
    return 0


if __name__ == "__main__":
    sys.exit(main())
