#!/usr/bin/env python3
"""Generates the project's own glTF 2.0 scenes, deterministically (same bytes every run).

Usage:
  scripts/make_scenes.py [OUTDIR] [NAME...]     write OUTDIR/NAME/NAME.gltf (default: the repo's
                                                scenes/, every scene) and print triangle counts
  scripts/make_scenes.py --check [OUTDIR]       regenerate into a temporary folder; exit 1 if any
                                                generated file differs from OUTDIR's copy
  scripts/make_scenes.py --validate [OUTDIR] [NAME...]
                                                parse the written files back and check them
                                                (buffers, accessors, min/max, names, extras,
                                                cameras, closed and outward-facing solids, and
                                                for the street: placement and camera framing)

Scenes: sphere_plane, box_plane (single files, embedded buffer) and street (street.gltf +
street.bin). Conventions: +Y up, metres, right-handed, cameras look down their -Z; every
primitive is indexed TRIANGLES (uint32 indices) with float POSITION and NORMAL; triangles are
counter-clockwise seen from outside. Standard library only.
"""

import base64
import json
import math
import os
import shutil
import struct
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "scenes"
GENERATOR = "aofield scripts/make_scenes.py"
ASPECT = 16.0 / 9.0

# Meshes that are open on purpose (single-sided ground quads); every other mesh must be closed.
OPEN_MESHES = {"Ground", "Road"}


# --------------------------------------------------------------------------------------------
# Numbers

def r6(x):
    """Round to 6 significant digits for the JSON (and turn -0.0 into 0.0)."""
    return float("%.6g" % x) + 0.0


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def f32_json(x):
    """Shortest decimal that reads back as the same float32 (for accessor min/max)."""
    x = f32(x)
    for digits in range(1, 10):
        v = float("%.*g" % (digits, x))
        if f32(v) == x:
            return v + 0.0
    return x


# --------------------------------------------------------------------------------------------
# Vectors and affine matrices (3x4, row-major, as a flat tuple of 12)

def add(a, b): return (a[0] + b[0], a[1] + b[1], a[2] + b[2])
def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def mul(a, s): return (a[0] * s, a[1] * s, a[2] * s)
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def length(a): return math.sqrt(dot(a, a))


def normalize(a):
    n = length(a)
    if n == 0.0:
        raise ValueError("zero-length vector")
    return (a[0] / n, a[1] / n, a[2] / n)


def norm2(x, y):
    n = math.hypot(x, y)
    return (x / n, y / n)


IDENTITY = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def mat_mul(a, b):
    """a * b: apply b first, then a."""
    out = []
    for r in range(3):
        row = a[4 * r:4 * r + 4]
        for c in range(4):
            v = row[0] * b[c] + row[1] * b[4 + c] + row[2] * b[8 + c]
            if c == 3:
                v += row[3]
            out.append(v)
    return tuple(out)


def compose(*ms):
    """compose(A, B, C) = A * B * C (C is applied first)."""
    out = IDENTITY
    for m in ms:
        out = mat_mul(out, m)
    return out


def translate(x, y, z): return (1.0, 0.0, 0.0, x, 0.0, 1.0, 0.0, y, 0.0, 0.0, 1.0, z)
def scale(x, y, z): return (x, 0.0, 0.0, 0.0, 0.0, y, 0.0, 0.0, 0.0, 0.0, z, 0.0)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return (1.0, 0.0, 0.0, 0.0, 0.0, c, -s, 0.0, 0.0, s, c, 0.0)


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return (c, 0.0, s, 0.0, 0.0, 1.0, 0.0, 0.0, -s, 0.0, c, 0.0)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return (c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def basis(ex, ey, ez, origin=(0.0, 0.0, 0.0)):
    """Matrix taking local x, y, z to the vectors ex, ey, ez and the origin to origin."""
    return (ex[0], ey[0], ez[0], origin[0], ex[1], ey[1], ez[1], origin[1],
            ex[2], ey[2], ez[2], origin[2])


def det3(m):
    return (m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8])
            + m[2] * (m[4] * m[9] - m[5] * m[8]))


def xform_point(m, p):
    return (m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3],
            m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7],
            m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11])


def xform_normal(m, n):
    """Normals go through the cofactor matrix (inverse transpose times det), sign-corrected."""
    a, b, c, d, e, f, g, h, i = m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]
    cof = ((e * i - f * h), -(d * i - f * g), (d * h - e * g),
           -(b * i - c * h), (a * i - c * g), -(a * h - b * g),
           (b * f - c * e), -(a * f - c * d), (a * e - b * d))
    out = (cof[0] * n[0] + cof[1] * n[1] + cof[2] * n[2],
           cof[3] * n[0] + cof[4] * n[1] + cof[5] * n[2],
           cof[6] * n[0] + cof[7] * n[1] + cof[8] * n[2])
    if det3(m) < 0:
        out = mul(out, -1.0)
    return normalize(out)


def quat_y(angle):
    return (0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2))


def quat_x(angle):
    return (math.sin(angle / 2), 0.0, 0.0, math.cos(angle / 2))


def quat_matrix(q):
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), 0.0,
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), 0.0,
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), 0.0)


def matrix_quat(m):
    """Rotation part of a 3x4 matrix to a unit quaternion (x, y, z, w)."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]
    tr = m00 + m11 + m22
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    if q[3] < 0:
        q = tuple(-c for c in q)
    return q


def look_at_quat(eye, target, up=(0.0, 1.0, 0.0)):
    """Rotation of a glTF camera node at eye looking at target (camera looks down its -Z)."""
    f = normalize(sub(target, eye))
    r = normalize(cross(f, up))
    u = cross(r, f)
    return matrix_quat(basis(r, u, mul(f, -1.0)))


def trs_matrix(node):
    t = node.get("translation", (0.0, 0.0, 0.0))
    q = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    s = node.get("scale", (1.0, 1.0, 1.0))
    return compose(translate(*t), quat_matrix(q), scale(*s))


# --------------------------------------------------------------------------------------------
# Deterministic pseudo-random numbers (64-bit LCG, independent of Python's random module)

class Rng:
    def __init__(self, seed):
        self.state = (seed * 2862933555777941757 + 3037000493) & 0xFFFFFFFFFFFFFFFF

    def next(self):
        self.state = (self.state * 6364136223846793005 + 1442695040888963407) & 0xFFFFFFFFFFFFFFFF
        return (self.state >> 11) / float(1 << 53)

    def uniform(self, a, b):
        return a + (b - a) * self.next()


# --------------------------------------------------------------------------------------------
# Mesh builder

class Mesh:
    """Accumulates positions, unit normals and CCW triangles."""

    def __init__(self):
        self.pos = []
        self.nrm = []
        self.idx = []

    def vertex(self, p, n):
        self.pos.append(tuple(p))
        self.nrm.append(normalize(n))
        return len(self.pos) - 1

    def tri(self, a, b, c):
        self.idx.append((a, b, c))

    def quad(self, a, b, c, d):
        self.idx.append((a, b, c))
        self.idx.append((a, c, d))

    def add(self, other, m=IDENTITY):
        base = len(self.pos)
        flip = det3(m) < 0
        self.pos.extend(xform_point(m, p) for p in other.pos)
        self.nrm.extend(xform_normal(m, n) for n in other.nrm)
        for a, b, c in other.idx:
            self.idx.append((base + a, base + c, base + b) if flip else (base + a, base + b, base + c))
        return self

    @property
    def triangles(self):
        return len(self.idx)

    def bounds(self, m=IDENTITY):
        pts = [xform_point(m, p) for p in self.pos]
        return (tuple(min(p[k] for p in pts) for k in range(3)),
                tuple(max(p[k] for p in pts) for k in range(3)))


def merged(*parts):
    """merged((mesh, matrix), ...) -> one Mesh."""
    out = Mesh()
    for part in parts:
        if isinstance(part, Mesh):
            out.add(part)
        else:
            out.add(part[0], part[1])
    return out


# --------------------------------------------------------------------------------------------
# 2D helpers: polygons, fillets, triangulation

def signed_area(poly):
    return 0.5 * sum(poly[i - 1][0] * poly[i][1] - poly[i][0] * poly[i - 1][1] for i in range(len(poly)))


def cross2(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def is_simple(poly):
    """True when no two non-adjacent edges of the closed polygon cross."""
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            c, d = poly[j], poly[(j + 1) % n]
            if (cross2(a, b, c) * cross2(a, b, d) < 0) and (cross2(c, d, a) * cross2(c, d, b) < 0):
                return False
    return True


def ear_clip(poly):
    """Triangulates a simple CCW polygon (no three consecutive collinear points)."""
    assert signed_area(poly) > 0, "polygon must be counter-clockwise"
    idx = list(range(len(poly)))
    tris = []

    def inside(p, a, b, c):
        return cross2(a, b, p) >= -1e-12 and cross2(b, c, p) >= -1e-12 and cross2(c, a, p) >= -1e-12

    while len(idx) > 3:
        m = len(idx)
        for t in range(m):
            i0, i1, i2 = idx[t - 1], idx[t], idx[(t + 1) % m]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross2(a, b, c) <= 1e-14:
                continue
            if any(inside(poly[j], a, b, c) for j in idx if j not in (i0, i1, i2)
                   and poly[j] != a and poly[j] != b and poly[j] != c):
                continue
            tris.append((i0, i1, i2))
            idx.pop(t)
            break
        else:
            raise ValueError("ear clipping failed (polygon not simple?)")
    tris.append(tuple(idx))
    return tris


def fillet_polygon(corners, seg):
    """corners: [(x, y, radius)], CCW. Each corner with radius > 0 becomes a circular arc of
    seg segments tangent to both edges (convex and concave corners alike)."""
    out = []
    n = len(corners)
    for k in range(n):
        x, y, r = corners[k]
        if r <= 0:
            out.append((x, y))
            continue
        a, c = corners[k - 1][:2], corners[(k + 1) % n][:2]
        d1 = norm2(a[0] - x, a[1] - y)
        d2 = norm2(c[0] - x, c[1] - y)
        half = 0.5 * math.acos(max(-1.0, min(1.0, d1[0] * d2[0] + d1[1] * d2[1])))
        t = r / math.tan(half)
        assert t < 0.999 * math.hypot(a[0] - x, a[1] - y) and t < 0.999 * math.hypot(c[0] - x, c[1] - y), \
            "fillet radius too large at corner %d" % k
        bis = norm2(d1[0] + d2[0], d1[1] + d2[1])
        cx, cy = x + bis[0] * r / math.sin(half), y + bis[1] * r / math.sin(half)
        a1 = math.atan2(y + d1[1] * t - cy, x + d1[0] * t - cx)
        a2 = math.atan2(y + d2[1] * t - cy, x + d2[0] * t - cx)
        delta = (a2 - a1 + math.pi) % (2 * math.pi) - math.pi
        for i in range(seg + 1):
            ang = a1 + delta * i / seg
            out.append((cx + r * math.cos(ang), cy + r * math.sin(ang)))
    return out


def rounded_rect(w, h, r, seg):
    hw, hh = w / 2, h / 2
    if r <= 0:
        return [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
    assert r < min(hw, hh)
    return fillet_polygon([(-hw, -hh, r), (hw, -hh, r), (hw, hh, r), (-hw, hh, r)], seg)


def regular_polygon(radius, n, phase=0.0):
    return [(radius * math.cos(phase + 2 * math.pi * i / n), radius * math.sin(phase + 2 * math.pi * i / n))
            for i in range(n)]


def arc_points(cx, cy, r, a0, a1, seg, include_start=True, include_end=True):
    pts = []
    for i in range(seg + 1):
        if (i == 0 and not include_start) or (i == seg and not include_end):
            continue
        a = a0 + (a1 - a0) * i / seg
        pts.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return pts


# --------------------------------------------------------------------------------------------
# Primitives (each returns a new closed Mesh in its own local frame)

def box(sx, sy, sz, center=(0.0, 0.0, 0.0)):
    """Axis-aligned box; 4 vertices per face so the normals are split at the hard edges."""
    m = Mesh()
    h = (sx / 2, sy / 2, sz / 2)
    for k in range(3):
        u, v = (k + 1) % 3, (k + 2) % 3
        for s in (1.0, -1.0):
            n = [0.0, 0.0, 0.0]
            n[k] = s
            corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
            if s < 0:
                corners.reverse()
            ids = []
            for cu, cv in corners:
                p = [0.0, 0.0, 0.0]
                p[k], p[u], p[v] = s * h[k], cu * h[u], cv * h[v]
                ids.append(m.vertex(add(center, p), n))
            m.quad(*ids)
    return m


def box_between(lo, hi):
    return box(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2],
               ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2))


def extrude(profile, depth, bevel=0.0, bevel_seg=2, smooth_deg=35.0):
    """Extrudes a CCW polygon in the XY plane along Z, from z = -depth/2 to +depth/2.
    bevel > 0 rounds the edges around both caps with a quarter circle of that radius.
    Normals are shared where the profile turns by less than smooth_deg, split otherwise."""
    P = [tuple(p) for p in profile]
    n = len(P)
    assert signed_area(P) > 0, "profile must be counter-clockwise"
    en = []
    for k in range(n):
        (x0, y0), (x1, y1) = P[k], P[(k + 1) % n]
        en.append(norm2(y1 - y0, -(x1 - x0)))
    cos_smooth = math.cos(math.radians(smooth_deg))
    offs, nin, nout = [], [], []
    for k in range(n):
        a, b = en[k - 1], en[k]
        mx, my = norm2(a[0] + b[0], a[1] + b[1])
        s = 1.0 / (mx * a[0] + my * a[1])
        offs.append((mx * s, my * s))
        if a[0] * b[0] + a[1] * b[1] > cos_smooth:
            nin.append((mx, my))
            nout.append((mx, my))
        else:
            nin.append(a)
            nout.append(b)
    h, b = depth / 2, bevel
    if b > 0:
        assert h > b, "bevel larger than half the depth"
        layers = []
        for zc, t0 in ((-(h - b), -math.pi / 2), (h - b, 0.0)):
            for j in range(bevel_seg + 1):
                th = t0 + (math.pi / 2) * j / bevel_seg
                layers.append((zc + b * math.sin(th), b * (1 - math.cos(th)), math.cos(th), math.sin(th)))
    else:
        layers = [(-h, 0.0, 1.0, 0.0), (h, 0.0, 1.0, 0.0)]
    m = Mesh()
    ring_in, ring_out = [], []
    for z, inset, c, s in layers:
        ri, ro = [], []
        for k in range(n):
            p = (P[k][0] - inset * offs[k][0], P[k][1] - inset * offs[k][1], z)
            vi = m.vertex(p, (nin[k][0] * c, nin[k][1] * c, s))
            vo = vi if nin[k] == nout[k] else m.vertex(p, (nout[k][0] * c, nout[k][1] * c, s))
            ri.append(vi)
            ro.append(vo)
        ring_in.append(ri)
        ring_out.append(ro)
    def solid_tri(a, b, c):
        # a rounded_box's corner arcs shrink to a point at the caps: skip the collapsed slivers
        pa, pb, pc = m.pos[a], m.pos[b], m.pos[c]
        if length(sub(pa, pb)) > 1e-9 and length(sub(pb, pc)) > 1e-9 and length(sub(pc, pa)) > 1e-9:
            m.tri(a, b, c)

    for L in range(len(layers) - 1):
        for k in range(n):
            k1 = (k + 1) % n
            a, b_, c, d = ring_out[L][k], ring_in[L][k1], ring_in[L + 1][k1], ring_out[L + 1][k]
            solid_tri(a, b_, c)
            solid_tri(a, c, d)
    cap = []
    for k in range(n):
        q = (P[k][0] - b * offs[k][0], P[k][1] - b * offs[k][1])
        if not cap or math.hypot(q[0] - cap[-1][0], q[1] - cap[-1][1]) > 1e-9:
            cap.append(q)
    if math.hypot(cap[0][0] - cap[-1][0], cap[0][1] - cap[-1][1]) <= 1e-9:
        cap.pop()
    assert is_simple(cap), "bevel too large for this profile (the cap outline self-intersects)"
    tris = ear_clip(cap)
    front = [m.vertex((x, y, h), (0, 0, 1)) for x, y in cap]
    back = [m.vertex((x, y, -h), (0, 0, -1)) for x, y in cap]
    for i0, i1, i2 in tris:
        m.tri(front[i0], front[i1], front[i2])
        m.tri(back[i0], back[i2], back[i1])
    return m


def rounded_box(sx, sy, sz, r, seg=2):
    """Box centred at the origin with all edges rounded by r."""
    if r <= 0:
        return box(sx, sy, sz)
    return extrude(rounded_rect(sx, sy, r, seg), sz, bevel=r, bevel_seg=seg)


def lathe(profile, seg, closed=False, sweep=None, smooth_deg=35.0):
    """Revolves a CCW profile in the (r, y) half-plane around the Y axis.
    profile: [(r, y)] or [(r, y, (nr, ny))] with an explicit outward normal.
    closed=False: the profile starts and ends on the axis (r = 0), giving a solid of revolution.
    closed=True: the profile is a loop away from the axis (a torus-like solid); with sweep < 2 pi
    the two ends are capped with the profile polygon."""
    pts = [(p[0], p[1], p[2] if len(p) > 2 else None) for p in profile]
    n = len(pts)
    if closed:
        assert all(p[0] > 0 for p in pts) and signed_area([p[:2] for p in pts]) > 0
    else:
        assert pts[0][0] == 0 and pts[-1][0] == 0 and all(p[0] > 0 for p in pts[1:-1])
        assert sweep is None, "partial sweeps only for closed loops"
    full = sweep is None
    total = 2 * math.pi if full else sweep
    rings = seg if full else seg + 1
    edges = n if closed else n - 1
    en = []
    for e in range(edges):
        (r0, y0, _), (r1, y1, _) = pts[e], pts[(e + 1) % n]
        en.append(norm2(y1 - y0, -(r1 - r0)))
    cos_smooth = math.cos(math.radians(smooth_deg))
    m = Mesh()

    def ring(r, y, nr, ny):
        out = []
        for i in range(rings):
            phi = total * i / seg
            c, s = math.cos(phi), math.sin(phi)
            out.append(m.vertex((r * c, y, -r * s), (nr * c, ny, -nr * s)))
        return out

    ring_in, ring_out = {}, {}
    for k, (r, y, nexp) in enumerate(pts):
        if r == 0:
            continue
        a = en[k - 1] if (closed or k > 0) else None
        b = en[k] if (closed or k < n - 1) else None
        if nexp is not None:
            ring_in[k] = ring_out[k] = ring(r, y, *norm2(*nexp))
        elif a is not None and b is not None and a[0] * b[0] + a[1] * b[1] > cos_smooth:
            ring_in[k] = ring_out[k] = ring(r, y, *norm2(a[0] + b[0], a[1] + b[1]))
        else:
            ring_in[k] = ring(r, y, *a) if a is not None else None
            ring_out[k] = ring(r, y, *b) if b is not None else None

    def pole(k, e, i):
        phi = total * (i + 0.5) / seg
        nexp = pts[k][2]
        nr, ny = norm2(*nexp) if nexp is not None else en[e]
        return m.vertex((0.0, pts[k][1], 0.0), (nr * math.cos(phi), ny, -nr * math.sin(phi)))

    for e in range(edges):
        k0, k1 = e, (e + 1) % n
        for i in range(seg):
            i1 = (i + 1) % rings
            if pts[k0][0] == 0:
                m.tri(pole(k0, e, i), ring_in[k1][i1], ring_in[k1][i])
            elif pts[k1][0] == 0:
                m.tri(ring_out[k0][i], ring_out[k0][i1], pole(k1, e, i))
            else:
                m.quad(ring_out[k0][i], ring_out[k0][i1], ring_in[k1][i1], ring_in[k1][i])
    if not full:
        poly = [(p[0], p[1]) for p in pts]
        tris = ear_clip(poly)
        for phi, sign in ((0.0, 1.0), (total, -1.0)):
            c, s = math.cos(phi), math.sin(phi)
            nrm = (sign * s, 0.0, sign * c)
            ids = [m.vertex((r * c, y, -r * s), nrm) for r, y in poly]
            for i0, i1, i2 in tris:
                if sign > 0:
                    m.tri(ids[i0], ids[i1], ids[i2])
                else:
                    m.tri(ids[i0], ids[i2], ids[i1])
    return m


def cylinder(r, h, seg):
    """Cylinder with flat caps, axis Y, from y = 0 to y = h."""
    return lathe([(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], seg)


def frustum(r0, r1, h, seg):
    """Cone frustum (r1 = 0 gives a cone), axis Y, from y = 0 to y = h."""
    if r1 <= 0:
        return lathe([(0.0, 0.0), (r0, 0.0), (0.0, h)], seg)
    return lathe([(0.0, 0.0), (r0, 0.0), (r1, h), (0.0, h)], seg)


def sphere(r, seg, rings):
    """UV sphere centred at the origin; one vertex ring per latitude, no degenerate triangles."""
    prof = []
    for j in range(rings + 1):
        t = math.pi * j / rings
        s, c = math.sin(t), -math.cos(t)
        prof.append((0.0 if j in (0, rings) else r * s, r * c, (s, c)))
    return lathe(prof, seg)


def torus(R, r, seg, tube_seg, sweep=None):
    """Torus around the Y axis (major radius R, tube radius r); sweep < 2 pi gives a capped arc."""
    prof = []
    for j in range(tube_seg):
        t = 2 * math.pi * j / tube_seg
        prof.append((R + r * math.cos(t), r * math.sin(t), (math.cos(t), math.sin(t))))
    return lathe(prof, seg, closed=True, sweep=sweep)


def capsule(r, h, seg, rings=8):
    """Capsule along Y from y = 0 to y = h (h >= 2 r), hemispherical ends."""
    assert h > 2 * r
    prof = [(0.0, 0.0, (0.0, -1.0))]
    for j in range(1, rings + 1):
        t = (math.pi / 2) * j / rings
        prof.append((r * math.sin(t), r - r * math.cos(t), (math.sin(t), -math.cos(t))))
    for j in range(rings):
        t = (math.pi / 2) * j / rings
        prof.append((r * math.cos(t), h - r + r * math.sin(t), (math.cos(t), math.sin(t))))
    prof.append((0.0, h, (0.0, 1.0)))
    return lathe(prof, seg)


def ellipsoid_between(center, axes, semi, seg=12, rings=6):
    """Ellipsoid with semi-axes semi along the orthonormal right-handed frame axes."""
    ex, ey, ez = axes
    return Mesh().add(sphere(1.0, seg, rings), basis(mul(ex, semi[0]), mul(ey, semi[1]), mul(ez, semi[2]), center))


def quad_ground(half):
    m = Mesh()
    ids = [m.vertex((x, 0.0, z), (0, 1, 0)) for x, z in ((-half, -half), (half, -half), (half, half), (-half, half))]
    m.tri(ids[0], ids[2], ids[1])
    m.tri(ids[0], ids[3], ids[2])
    return m


# Frames for Y-axis primitives pointed elsewhere
Y_TO_X = rot_z(-math.pi / 2)   # local +Y -> +X
Y_TO_Z = rot_x(math.pi / 2)    # local +Y -> +Z
XY_PROFILE_ALONG_X = rot_y(-math.pi / 2)   # extrude(): profile x -> +Z, extrusion axis -> -X


# --------------------------------------------------------------------------------------------
# glTF document

class Document:
    def __init__(self):
        self.nodes = []        # glTF node dicts (plus private keys starting with '_')
        self.meshes = []       # (name, Mesh)
        self.cameras = []
        self._mesh_ids = {}
        self._names = set()

    def mesh(self, mesh, name):
        key = id(mesh)
        if key not in self._mesh_ids:
            self.meshes.append((name, mesh))
            self._mesh_ids[key] = len(self.meshes) - 1
        return self._mesh_ids[key]

    def node(self, name, mesh=None, mesh_name=None, children=(), translation=None, rotation=None,
             scale_=None, extras=None):
        assert name not in self._names, "duplicate node name " + name
        self._names.add(name)
        nd = {"name": name}
        if mesh is not None:
            nd["mesh"] = self.mesh(mesh, mesh_name or name)
        if translation is not None:
            nd["translation"] = [r6(v) for v in translation]
        if rotation is not None:
            nd["rotation"] = [r6(v) for v in rotation]
        if scale_ is not None:
            nd["scale"] = [r6(v) for v in scale_]
        if children:
            nd["children"] = list(children)
        if extras is not None:
            nd["extras"] = extras
        self.nodes.append(nd)
        return len(self.nodes) - 1

    def camera(self, name, eye, target, yfov, znear, zfar, aspect=ASPECT):
        self.cameras.append({"name": name, "type": "perspective",
                             "perspective": {"aspectRatio": r6(aspect), "yfov": r6(yfov),
                                             "zfar": r6(zfar), "znear": r6(znear)}})
        idx = self.node(name, translation=eye, rotation=look_at_quat(eye, target))
        self.nodes[idx]["camera"] = len(self.cameras) - 1
        # keep "camera" right after "name" in the written JSON
        nd = self.nodes[idx]
        self.nodes[idx] = {"name": nd["name"], "camera": nd["camera"],
                           **{k: v for k, v in nd.items() if k not in ("name", "camera")}}
        return idx

    def set_translation(self, idx, t):
        nd = self.nodes[idx]
        items = list(nd.items())
        nd.clear()
        nd["name"] = items[0][1]
        for k, v in items[1:]:
            if k == "mesh":
                nd[k] = v
        nd["translation"] = [r6(v) for v in t]
        for k, v in items[1:]:
            if k not in ("mesh", "translation"):
                nd[k] = v

    def roots(self):
        kids = {c for nd in self.nodes for c in nd.get("children", ())}
        return [i for i in range(len(self.nodes)) if i not in kids]

    def world_bounds(self, idx, parent=IDENTITY, ignore_translation=False):
        """AABB of a node's subtree in the frame of its parent (matrix parent)."""
        nd = self.nodes[idx]
        local = trs_matrix(nd)
        if ignore_translation:
            local = trs_matrix({k: v for k, v in nd.items() if k != "translation"})
        m = mat_mul(parent, local)
        lo, hi = [math.inf] * 3, [-math.inf] * 3
        if "mesh" in nd:
            blo, bhi = self.meshes[nd["mesh"]][1].bounds(m)
            lo = [min(a, b) for a, b in zip(lo, blo)]
            hi = [max(a, b) for a, b in zip(hi, bhi)]
        for c in nd.get("children", ()):
            blo, bhi = self.world_bounds(c, m)
            lo = [min(a, b) for a, b in zip(lo, blo)]
            hi = [max(a, b) for a, b in zip(hi, bhi)]
        return lo, hi

    def subtree_triangles(self, idx):
        nd = self.nodes[idx]
        n = self.meshes[nd["mesh"]][1].triangles if "mesh" in nd else 0
        return n + sum(self.subtree_triangles(c) for c in nd.get("children", ()))

    def serialize(self, bin_uri=None):
        """Returns (gltf_text, bin_bytes or None). bin_uri=None embeds the buffer as base64."""
        blob = bytearray()
        views, accessors, meshes = [], [], []

        def view(data, target):
            while len(blob) % 4:
                blob.append(0)
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
            blob.extend(data)
            return len(views) - 1

        for name, mesh in self.meshes:
            flat_p = [c for p in mesh.pos for c in p]
            flat_n = [c for nn in mesh.nrm for c in nn]
            flat_i = [i for t in mesh.idx for i in t]
            assert all(math.isfinite(v) for v in flat_p + flat_n)
            pbytes = struct.pack("<%df" % len(flat_p), *flat_p)
            p32 = struct.unpack("<%df" % len(flat_p), pbytes)
            count = len(mesh.pos)
            a = len(accessors)
            accessors.append({"bufferView": view(pbytes, 34962), "componentType": 5126, "count": count,
                              "type": "VEC3", "min": [f32_json(min(p32[k::3])) for k in range(3)],
                              "max": [f32_json(max(p32[k::3])) for k in range(3)]})
            accessors.append({"bufferView": view(struct.pack("<%df" % len(flat_n), *flat_n), 34962),
                              "componentType": 5126, "count": count, "type": "VEC3"})
            accessors.append({"bufferView": view(struct.pack("<%dI" % len(flat_i), *flat_i), 34963),
                              "componentType": 5125, "count": len(flat_i), "type": "SCALAR"})
            meshes.append({"name": name, "primitives": [
                {"attributes": {"POSITION": a, "NORMAL": a + 1}, "indices": a + 2, "mode": 4}]})
        while len(blob) % 4:
            blob.append(0)
        buf = {"byteLength": len(blob)}
        if bin_uri is None:
            buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode("ascii")
        else:
            buf["uri"] = bin_uri
        doc = {"asset": {"version": "2.0", "generator": GENERATOR},
               "scene": 0,
               "scenes": [{"nodes": self.roots()}],
               "nodes": self.nodes}
        if self.cameras:
            doc["cameras"] = self.cameras
        doc.update({"meshes": meshes, "accessors": accessors, "bufferViews": views, "buffers": [buf]})
        return to_json(doc) + "\n", (bytes(blob) if bin_uri is not None else None)


def to_json(v, ind=0):
    """Stable, readable JSON: objects one key a line, lists of scalars on one line."""
    pad = "  "
    if isinstance(v, dict):
        if not v:
            return "{}"
        items = ["%s%s: %s" % (pad * (ind + 1), json.dumps(k), to_json(x, ind + 1)) for k, x in v.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad * ind + "}"
    if isinstance(v, (list, tuple)):
        if all(not isinstance(x, (dict, list, tuple)) for x in v):
            return "[" + ", ".join(to_json(x) for x in v) + "]"
        items = [pad * (ind + 1) + to_json(x, ind + 1) for x in v]
        return "[\n" + ",\n".join(items) + "\n" + pad * ind + "]"
    if isinstance(v, float):
        assert math.isfinite(v)
    return json.dumps(v)


def aofield(res, padding):
    return {"aofield": {"res": list(res), "padding": r6(padding)}}


def aodecal(res, height):
    return {"aodecal": {"res": list(res), "plane": "auto", "height": r6(height)}}


# --------------------------------------------------------------------------------------------
# Scenes 1 and 2: closed-form checks

LENS = dict(yfov=math.radians(50.0), znear=0.05, zfar=200.0)


def build_sphere_plane():
    doc = Document()
    doc.node("Sphere", Mesh().add(sphere(1.0, 128, 64), translate(0.0, 2.0, 0.0)),
             extras=aofield((16, 16, 16), 2.0))
    doc.node("Ground", quad_ground(20.0))
    doc.camera("Camera", (0.0, 4.0, 7.0), (0.0, 0.5, 0.0), **LENS)
    return doc


def build_box_plane():
    doc = Document()
    doc.node("Box", box(1.0, 0.6, 0.8, (0.0, 0.3, 0.0)), extras=aofield((16, 12, 16), 0.5))
    doc.node("Ground", quad_ground(20.0))
    doc.camera("Camera", (1.8, 1.6, 2.6), (0.0, 0.2, 0.0), **LENS)
    return doc


def build_disc_plane():
    # Decal check: a thin disc lying on the ground (radius 1, thickness 0.05).
    doc = Document()
    doc.node("Disc", cylinder(1.0, 0.05, 96), extras=aodecal((128, 128), 0.5))
    doc.node("Ground", quad_ground(20.0))
    doc.camera("Camera", (0.0, 3.5, 2.5), (0.0, 0.0, 0.0), **LENS)
    return doc


def build_slab_plane():
    # Decal check with sharp height changes: a 1.6 x 0.12 x 0.8 slab on the ground.
    doc = Document()
    doc.node("Slab", box(1.6, 0.12, 0.8, (0.0, 0.06, 0.0)), extras=aodecal((128, 64), 0.4))
    doc.node("Ground", quad_ground(20.0))
    doc.camera("Camera", (0.8, 2.2, 1.9), (0.0, 0.0, 0.0), **LENS)
    return doc


# --------------------------------------------------------------------------------------------
# Scene 3: the street. Street runs along X; road at y = 0 for z > 0; curb z in [-0.15, 0];
# sidewalk z in [-3, -0.15], top at y = 0.15; facade front face at z = -3 (recesses to -3.2).

SIDEWALK_Y = 0.15
WALL_Z = -3.0
STREET_X = (-25.0, 25.0)


def facade_mesh():
    """A 40 m x 8 m wall: a solid back layer plus a front layer of boxes that leaves
    rectangular openings, in which recessed door panels and window panes sit."""
    x0, x1, top = STREET_X[0], STREET_X[1], 8.0
    back_z, mid_z, front_z = WALL_Z - 0.5, WALL_Z - 0.2, WALL_Z
    doors = [(1.15, 2.15), (-7.4, -6.4)]
    shop = [(-4.6, -0.4), (3.8, 7.4), (-12.5, -9.5), (9.5, 12.5), (-19.5, -16.5), (16.5, 19.5)]
    openings = [(a, b, SIDEWALK_Y, 2.35, "door") for a, b in doors]
    openings += [(a, b, 0.75, 2.55, "shop") for a, b in shop]
    for xc in (-21.0, -18.0, -15.0, -12.0, -9.0, -6.0, -3.0, 0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0, 21.0):
        for ya, yb in ((3.4, 4.9), (5.8, 7.3)):
            openings.append((xc - 0.6, xc + 0.6, ya, yb, "window"))
    m = Mesh()
    m.add(box_between((x0, 0.0, back_z), (x1, top, mid_z)))
    xs = sorted({x0, x1} | {o[0] for o in openings} | {o[1] for o in openings})
    strips = []
    for xa, xb in zip(xs, xs[1:]):
        holes = sorted((o[2], o[3]) for o in openings if o[0] <= xa and o[1] >= xb)
        solid, y = [], 0.0
        for ya, yb in holes:
            if ya > y:
                solid.append((y, ya))
            y = max(y, yb)
        if y < top:
            solid.append((y, top))
        if strips and strips[-1][2] == solid:
            strips[-1][1] = xb
        else:
            strips.append([xa, xb, solid])
    for xa, xb, solid in strips:
        for ya, yb in solid:
            m.add(box_between((xa, ya, mid_z), (xb, yb, front_z)))
    for xa, xb, ya, yb, kind in openings:
        if kind == "door":
            m.add(box_between((xa, ya, mid_z), (xb, yb, mid_z + 0.05)))
            m.add(box_between((xb - 0.16, 1.0, mid_z + 0.05), (xb - 0.06, 1.05, mid_z + 0.1)))  # handle
        else:
            m.add(box_between((xa, ya, mid_z), (xb, yb, mid_z + 0.03)))
            m.add(box_between((0.5 * (xa + xb) - 0.03, ya, mid_z + 0.03), (0.5 * (xa + xb) + 0.03, yb, mid_z + 0.08)))
            if kind == "window":
                m.add(box_between((xa - 0.05, ya - 0.06, mid_z), (xb + 0.05, ya, front_z + 0.06)))  # sill
    return m


def curb_mesh():
    prof = fillet_polygon([(-0.15, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, SIDEWALK_Y, 0.04), (-0.15, SIDEWALK_Y, 0.0)], 6)
    return Mesh().add(extrude(prof, STREET_X[1] - STREET_X[0]), XY_PROFILE_ALONG_X)


# ---- props -----------------------------------------------------------------------------------

def car_body():
    """Sedan side profile (length along X, front at +X) with wheel arches, rounded edges."""
    wheel_x, wheel_y, arch_r, floor = 1.38, 0.32, 0.38, 0.22
    th = math.asin((floor - wheel_y) / arch_r)       # where the arch meets the floor line
    corners = [(-2.18, floor, 0.1)]
    for xc in (-wheel_x, wheel_x):
        for x, y in arc_points(xc, wheel_y, arch_r, math.pi - th, th, 24):
            corners.append((x, y, 0.0))
    corners += [(2.15, floor, 0.1), (2.25, 0.62, 0.14), (2.02, 0.8, 0.1), (1.0, 0.98, 0.08),
                (-1.95, 0.98, 0.08), (-2.25, 0.82, 0.12)]
    return extrude(fillet_polygon(corners, 5), 1.8, bevel=0.04, bevel_seg=4)


def car_cabin():
    prof = fillet_polygon([(1.1, 0.93, 0.0), (0.25, 1.45, 0.14), (-0.85, 1.45, 0.2), (-1.75, 0.96, 0.0)], 6)
    return extrude(prof, 1.5, bevel=0.1, bevel_seg=4)


def car_wheel():
    """Tire (torus) and rim, axis along local Y, hub cap facing +Y."""
    tire = torus(0.225, 0.095, 64, 24)
    rim = lathe([(0.0, -0.07), (0.15, -0.07), (0.162, -0.055), (0.162, 0.055), (0.15, 0.07),
                 (0.07, 0.062), (0.055, 0.085), (0.0, 0.09)], 48)
    return merged(tire, rim)


def build_car(doc, rotation=None):
    wheel = car_wheel()
    kids = [doc.node("Car_Body", car_body()), doc.node("Car_Cabin", car_cabin())]
    for name, x, z in (("FL", 1.38, -0.775), ("FR", 1.38, 0.775), ("RL", -1.38, -0.775), ("RR", -1.38, 0.775)):
        kids.append(doc.node("Car_Wheel" + name, wheel, mesh_name="CarWheel", translation=(x, 0.32, z),
                             rotation=quat_x(math.pi / 2 if z > 0 else -math.pi / 2)))
    return doc.node("Car", children=kids, rotation=rotation, extras=aofield((32, 8, 16), 0.6))


def build_mailbox(doc):
    post = merged((rounded_box(0.1, 0.92, 0.1, 0.008), translate(0.0, 0.46, 0.0)),
                  (rounded_box(0.16, 0.02, 0.4, 0.004), translate(0.0, 0.89, 0.0)))
    tunnel = [(-0.09, 0.0, 0.012), (0.09, 0.0, 0.012)]
    tunnel += [(x, y, 0.0) for x, y in arc_points(0.0, 0.12, 0.09, 0.0, math.pi, 20)]
    box_prof = fillet_polygon(tunnel, 3)
    door_prof = [(x * 1.06, y * 1.06 - 0.006) for x, y in box_prof]
    mbox = merged((extrude(box_prof, 0.48, bevel=0.006, bevel_seg=2), translate(0.0, 0.9, 0.0)),
                  (extrude(door_prof, 0.014, bevel=0.003, bevel_seg=1), translate(0.0, 0.9, 0.245)),
                  (rounded_box(0.02, 0.03, 0.02, 0.004), translate(0.0, 1.035, 0.262)))
    flag = merged((cylinder(0.012, 0.012, 16), compose(translate(0.09, 0.99, -0.1), Y_TO_X)),
                  (box(0.008, 0.03, 0.2), translate(0.106, 0.99, -0.02)),
                  (box(0.008, 0.07, 0.06), translate(0.106, 1.01, 0.1)))
    kids = [doc.node("Mailbox_Post", post), doc.node("Mailbox_Box", mbox), doc.node("Mailbox_Flag", flag)]
    return doc.node("Mailbox", children=kids, extras=aofield((8, 16, 8), 0.35))


def build_bench(doc):
    """Park bench: length along X, seat facing +Z; two cast side frames, wooden slats."""
    seat = Mesh()
    for zc in (-0.165, -0.06, 0.045, 0.15):
        seat.add(rounded_box(1.8, 0.035, 0.085, 0.01), translate(0.0, 0.4325, zc))
    # back posts run from (z, y) = (-0.22, 0.38) to (-0.35, 0.87)
    p0, p1 = (-0.22, 0.38), (-0.35, 0.87)
    plen = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    tilt = math.atan2(p1[0] - p0[0], p1[1] - p0[1])       # negative: leans back
    ty, tz = math.cos(tilt), math.sin(tilt)              # unit direction (y, z) along the post
    fy, fz = -tz, ty                                     # front-facing normal in the (y, z) plane
    back = Mesh()
    for s in (0.4, 0.62, 0.84):
        cy = p0[1] + ty * plen * s + fy * 0.04
        cz = p0[0] + tz * plen * s + fz * 0.04
        back.add(rounded_box(1.8, 0.085, 0.03, 0.01), compose(translate(0.0, cy, cz), rot_x(tilt)))
    frame = merged(
        (rounded_box(0.05, 0.415, 0.06, 0.008), translate(0.0, 0.2075, 0.17)),     # front leg
        (rounded_box(0.05, 0.415, 0.06, 0.008), translate(0.0, 0.2075, -0.2)),     # rear leg
        (rounded_box(0.05, 0.05, 0.5, 0.008), translate(0.0, 0.39, -0.01)),        # seat rail
        (rounded_box(0.05, plen, 0.05, 0.008),
         compose(translate(0.0, 0.5 * (p0[1] + p1[1]), 0.5 * (p0[0] + p1[0])), rot_x(tilt))),
        (rounded_box(0.04, 0.25, 0.04, 0.008), translate(0.0, 0.535, 0.2)),        # arm support
        (capsule(0.022, 0.54, 16, 4), compose(translate(0.0, 0.67, -0.29), Y_TO_Z)),   # armrest
    )
    kids = [doc.node("Bench_Seat", seat), doc.node("Bench_Back", back),
            doc.node("Bench_FrameL", frame, mesh_name="BenchFrame", translation=(-0.78, 0.0, 0.0)),
            doc.node("Bench_FrameR", frame, mesh_name="BenchFrame", translation=(0.78, 0.0, 0.0))]
    return doc.node("Bench", children=kids, extras=aofield((16, 8, 8), 0.4))


_POT = None


def pot_mesh():
    global _POT
    if _POT is None:
        _POT = lathe([(0.0, 0.0), (0.15, 0.0), (0.162, 0.012), (0.22, 0.36), (0.258, 0.368), (0.262, 0.385),
                      (0.262, 0.42), (0.232, 0.42), (0.222, 0.39), (0.0, 0.39)], 48)
    return _POT


def foliage(seed, balls=20, leaves=40):
    """A bush: a stem, overlapping spheres and flattened-ellipsoid leaves around (0, 0.68, 0)."""
    rng = Rng(seed)
    c = (0.0, 0.64, 0.0)
    m = merged((capsule(0.02, 0.35, 12, 3), translate(0.0, 0.36, 0.0)),
               (sphere(0.2, 20, 10), translate(*c)))
    for i in range(6):                               # a low ring that fills the pot's rim
        a = 2 * math.pi * (i + rng.uniform(-0.2, 0.2)) / 6
        m.add(sphere(rng.uniform(0.11, 0.13), 20, 10), translate(0.17 * math.cos(a), 0.5, 0.17 * math.sin(a)))
    for _ in range(balls):
        phi, u = rng.uniform(0, 2 * math.pi), rng.uniform(-0.45, 1.0)
        d = (math.sqrt(1 - u * u) * math.cos(phi), u, math.sqrt(1 - u * u) * math.sin(phi))
        m.add(sphere(rng.uniform(0.1, 0.16), 20, 10), translate(*add(c, mul(d, rng.uniform(0.12, 0.2)))))
    for _ in range(leaves):
        phi, u = rng.uniform(0, 2 * math.pi), rng.uniform(-0.35, 0.95)
        d = (math.sqrt(1 - u * u) * math.cos(phi), u, math.sqrt(1 - u * u) * math.sin(phi))
        ex = normalize(add(d, (0.0, 0.25, 0.0)))       # leaves point outward and a little up
        side = cross(ex, (0.0, 1.0, 0.0))
        ez = normalize(side) if length(side) > 1e-3 else (0.0, 0.0, 1.0)
        ey = cross(ez, ex)
        twist = rng.uniform(-0.6, 0.6)
        ey, ez = add(mul(ey, math.cos(twist)), mul(ez, math.sin(twist))), add(mul(ez, math.cos(twist)), mul(ey, -math.sin(twist)))
        m.add(ellipsoid_between(add(c, mul(d, 0.28)), (ex, ey, ez), (0.085, 0.011, 0.042)))
    return m


def build_plant(doc, name, seed, rotation=None, scale_=None):
    kids = [doc.node(name + "_Pot", pot_mesh(), mesh_name="Pot"),
            doc.node(name + "_Foliage", foliage(seed))]
    return doc.node(name, children=kids, rotation=rotation, scale_=scale_, extras=aofield((8, 12, 8), 0.35))


def build_trash_can(doc):
    taper = lambda y: 0.265 + 0.02 * y / 0.84
    prof = [(0.0, 0.0), (0.25, 0.0), (0.262, 0.008), (taper(0.03), 0.03)]
    for yc in (0.2, 0.45, 0.7):
        for dy, dr in ((-0.03, 0.0), (-0.016, 0.011), (0.016, 0.011), (0.03, 0.0)):
            prof.append((taper(yc + dy) + dr, yc + dy))
    prof += [(taper(0.83), 0.83), (0.27, 0.845), (0.0, 0.845)]
    body = merged(lathe(prof, 64), (torus(0.287, 0.013, 64, 10), translate(0.0, 0.84, 0.0)))
    lid_prof = [(0.0, 0.842), (0.296, 0.842), (0.302, 0.848), (0.302, 0.862), (0.292, 0.872)]
    lid_prof += [(0.28 * math.cos(a), 0.872 + 0.03 * math.sin(a)) for a in
                 (math.pi / 2 * j / 8 for j in range(1, 8))]
    lid_prof += [(0.0, 0.902)]
    lid = merged(lathe(lid_prof, 64), (torus(0.05, 0.011, 24, 8), compose(translate(0.0, 0.895, 0.0), Y_TO_X)))
    kids = [doc.node("TrashCan_Body", body), doc.node("TrashCan_Lid", lid)]
    return doc.node("TrashCan", children=kids, extras=aofield((8, 8, 8), 0.35))


def build_lamp_post(doc):
    """Street lamp: arm along local +X. The pole (11 cm) is thinner than one field voxel."""
    base = lathe([(0.0, 0.0), (0.2, 0.0), (0.2, 0.05), (0.17, 0.08), (0.15, 0.2), (0.125, 0.34),
                  (0.105, 0.44), (0.1, 0.5), (0.085, 0.52), (0.075, 0.6), (0.0, 0.6)], 48)
    elbow_frame = basis((-1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, -1.0, 0.0), (0.3, 4.15, 0.0))
    pole = merged((cylinder(0.055, 3.65, 32), translate(0.0, 0.55, 0.0)),
                  (frustum(0.085, 0.058, 0.14, 32), translate(0.0, 0.58, 0.0)),     # collar on the base
                  (sphere(0.07, 24, 12), translate(0.0, 4.22, 0.0)),
                  (torus(0.3, 0.035, 32, 16, sweep=math.pi / 2), elbow_frame),
                  (cylinder(0.035, 0.9, 24), compose(translate(0.28, 4.45, 0.0), Y_TO_X)))
    head = merged(lathe([(0.0, 4.28), (0.2, 4.28), (0.212, 4.3), (0.185, 4.38), (0.14, 4.45),
                         (0.08, 4.5), (0.045, 4.53), (0.0, 4.53)], 48),
                  (sphere(0.07, 24, 12), translate(0.0, 4.28, 0.0)),
                  (torus(0.204, 0.013, 48, 8), translate(0.0, 4.292, 0.0)))
    kids = [doc.node("LampPost_Base", base), doc.node("LampPost_Pole", pole),
            doc.node("LampPost_Head", head, translation=(1.15, 0.0, 0.0))]
    return kids


def pentagon_nut(r, h):
    """Pentagonal operating nut, axis Y from 0 to h (flat faces: hard edges)."""
    return Mesh().add(extrude(regular_polygon(r, 5, math.pi / 2), h, bevel=0.003, bevel_seg=1),
                      compose(translate(0.0, h / 2, 0.0), rot_x(-math.pi / 2)))


def fire_hydrant_mesh():
    prof = [(0.0, 0.0), (0.16, 0.0), (0.16, 0.035), (0.13, 0.045), (0.115, 0.065), (0.11, 0.09),
            (0.11, 0.5), (0.132, 0.515), (0.132, 0.55), (0.12, 0.56)]
    prof += [(0.12 * math.cos(a), 0.56 + 0.12 * math.sin(a), (math.cos(a), math.sin(a)))
             for a in (math.pi / 2 * j / 10 for j in range(1, 10))]
    prof += [(0.0, 0.68, (0.0, 1.0))]
    m = merged(lathe(prof, 48), (pentagon_nut(0.035, 0.07), translate(0.0, 0.675, 0.0)))
    for sx in (-1.0, 1.0):      # hose nozzles to both sides
        frame = compose(translate(0.0, 0.42, 0.0), rot_z(-sx * math.pi / 2))   # local +Y -> sx * X
        m.add(cylinder(0.035, 0.17, 32), frame)
        m.add(cylinder(0.045, 0.03, 32), compose(frame, translate(0.0, 0.17, 0.0)))
        m.add(pentagon_nut(0.02, 0.02), compose(frame, translate(0.0, 0.2, 0.0)))
    front = compose(translate(0.0, 0.4, 0.0), Y_TO_Z)     # pumper nozzle toward +Z (the street)
    m.add(cylinder(0.055, 0.17, 32), front)
    m.add(cylinder(0.066, 0.035, 32), compose(front, translate(0.0, 0.17, 0.0)))
    m.add(pentagon_nut(0.025, 0.02), compose(front, translate(0.0, 0.205, 0.0)))
    return m


# ---- flat props for decals -------------------------------------------------------------------

def manhole_mesh():
    prof = [(0.0, 0.0), (0.35, 0.0), (0.35, 0.022), (0.342, 0.03)]
    for r in (0.29, 0.2, 0.11):
        prof += [(r + 0.006, 0.03), (r + 0.003, 0.025), (r - 0.003, 0.025), (r - 0.006, 0.03)]
    prof += [(0.0, 0.03)]
    return lathe(prof, 96)


def drain_grate_mesh():
    m = Mesh()
    t = 0.025
    for zc in (-0.155, 0.155):                       # rails along the curb
        m.add(box(0.6, t, 0.04, (0.0, t / 2, zc)))
    for xc in (-0.28, 0.28):                         # end bars
        m.add(box(0.04, t, 0.27, (xc, t / 2, 0.0)))
    n, w = 8, 0.03
    gap = (0.52 - n * w) / (n + 1)
    for i in range(n):                               # bars with gaps between
        m.add(box(w, t, 0.27, (-0.26 + gap + w / 2 + i * (w + gap), t / 2, 0.0)))
    return m


# ---- the scene -------------------------------------------------------------------------------

def build_street():
    doc = Document()
    ground = [doc.node("Road", quad_ground(30.0)),
              doc.node("Sidewalk", box_between((STREET_X[0], 0.0, WALL_Z), (STREET_X[1], SIDEWALK_Y, -0.15))),
              doc.node("Curb", curb_mesh()),
              doc.node("Facade", facade_mesh())]
    doc.node("Ground", children=ground)

    def place(idx, x, y, z=None, zmin=None):
        """Put a prop's local origin at (x, y, z); zmin puts its AABB's back face there instead."""
        if zmin is not None:
            lo, _ = doc.world_bounds(idx, ignore_translation=True)
            z = zmin - lo[2]
        doc.set_translation(idx, (x, y, z))

    # Car parked at the curb beyond the other props (front toward -X: rotated 180 degrees).
    car = build_car(doc, rotation=(0.0, 1.0, 0.0, 0.0))
    place(car, 9.5, 0.0, 1.25)

    place(build_mailbox(doc), 6.3, SIDEWALK_Y, -0.75)

    lamp = doc.node("LampPost", children=build_lamp_post(doc), rotation=quat_y(-math.pi / 2),
                    extras=aofield((8, 32, 8), 0.4))          # arm (local +X) over the road (+Z)
    place(lamp, 4.6, SIDEWALK_Y, -0.55)

    place(build_trash_can(doc), 3.2, SIDEWALK_Y, zmin=WALL_Z + 0.1)
    place(build_bench(doc), -1.5, SIDEWALK_Y, zmin=WALL_Z + 0.3)          # 0.3 m from the wall
    place(build_plant(doc, "PottedPlant1", 1), -2.92, SIDEWALK_Y, zmin=WALL_Z + 0.08)
    place(build_plant(doc, "PottedPlant2", 2, rotation=quat_y(math.radians(35.0)), scale_=(1.15, 1.0, 0.9)),
          -0.04, SIDEWALK_Y, zmin=WALL_Z + 0.08)
    place(doc.node("FireHydrant", fire_hydrant_mesh(), extras=aofield((8, 12, 8), 0.3)), -6.5, SIDEWALK_Y, -0.55)

    place(doc.node("ManholeCover", manhole_mesh(), extras=aodecal((96, 96), 0.3)), 1.0, 0.0, 3.3)
    place(doc.node("DoorMat", rounded_box(0.9, 0.02, 0.6, 0.006), extras=aodecal((96, 64), 0.3)),
          1.65, SIDEWALK_Y + 0.01, zmin=WALL_Z + 0.07)
    place(doc.node("DrainGrate", drain_grate_mesh(), extras=aodecal((112, 64), 0.3)), -3.6, 0.0, 0.25)

    lens = dict(znear=0.05, zfar=300.0)
    doc.camera("StreetView", (-9.0, 1.6, 4.5), (2.5, 0.6, -1.6), yfov=math.radians(55.0), **lens)
    doc.camera("Overview", (2.6, 7.5, 10.0), (2.6, 0.2, -1.0), yfov=math.radians(60.0), **lens)
    doc.camera("BenchCloseup", (0.6, 1.25, -0.3), (-1.6, 0.5, -2.4), yfov=math.radians(50.0), **lens)
    return doc


# name -> (builder, external .bin?)
SCENES = {
    "sphere_plane": (build_sphere_plane, False),
    "box_plane": (build_box_plane, False),
    "disc_plane": (build_disc_plane, False),
    "slab_plane": (build_slab_plane, False),
    "street": (build_street, True),
}


def generate(outdir, names, verbose=True):
    written = []
    for name in names:
        builder, external = SCENES[name]
        doc = builder()
        folder = Path(outdir) / name
        folder.mkdir(parents=True, exist_ok=True)
        text, blob = doc.serialize(bin_uri=(name + ".bin") if external else None)
        files = [(folder / (name + ".gltf"), text.encode("utf-8"))]
        if blob is not None:
            files.append((folder / (name + ".bin"), blob))
        for path, data in files:
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_bytes(data)
            os.replace(tmp, path)
            written.append(path)
        if verbose:
            total = sum(doc.subtree_triangles(r) for r in doc.roots())
            print("%s: %d triangles, %d nodes, %d meshes -> %s" % (
                name, total, len(doc.nodes), len(doc.meshes), ", ".join(str(p) for p, _ in files)))
            for r in doc.roots():
                nd = doc.nodes[r]
                if "camera" in nd:
                    continue
                tag = "aofield" if "aofield" in nd.get("extras", {}) else \
                      "aodecal" if "aodecal" in nd.get("extras", {}) else "static"
                print("  %-14s %-8s %7d" % (nd["name"], tag, doc.subtree_triangles(r)))
    return written


def check(outdir):
    """Regenerate into a temporary folder and compare byte for byte."""
    tmp = tempfile.mkdtemp(prefix="make_scenes_")
    try:
        bad = 0
        for path in generate(tmp, list(SCENES), verbose=False):
            rel = path.relative_to(tmp)
            committed = Path(outdir) / rel
            if not committed.exists():
                print("missing: %s" % committed)
                bad += 1
            elif committed.read_bytes() != path.read_bytes():
                print("differs: %s" % committed)
                bad += 1
        print("check: %s" % ("OK, scenes are up to date" if not bad else "%d file(s) out of date; "
                             "rerun scripts/make_scenes.py" % bad))
        return 1 if bad else 0
    finally:
        shutil.rmtree(tmp)


# --------------------------------------------------------------------------------------------
# Validation: reads the files back with no help from the builders above

FIELDED = {"Car": 0.0, "Mailbox": SIDEWALK_Y, "Bench": SIDEWALK_Y, "PottedPlant1": SIDEWALK_Y,
           "PottedPlant2": SIDEWALK_Y, "TrashCan": SIDEWALK_Y, "LampPost": SIDEWALK_Y, "FireHydrant": SIDEWALK_Y}
DECALS = {"ManholeCover": 0.0, "DoorMat": SIDEWALK_Y, "DrainGrate": 0.0}
STATIC = ("Road", "Sidewalk", "Curb", "Facade")
CAMERAS = {"sphere_plane": ["Camera"], "box_plane": ["Camera"], "disc_plane": ["Camera"], "slab_plane": ["Camera"],
           "street": ["StreetView", "Overview", "BenchCloseup"]}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
CTYPES = {5126: ("f", 4), 5125: ("I", 4), 5123: ("H", 2), 5121: ("B", 1)}


class Invalid(Exception):
    pass


def need(cond, msg):
    if not cond:
        raise Invalid(msg)


def is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def read_accessor(doc, buffers, ai):
    need(0 <= ai < len(doc["accessors"]), "accessor %d missing" % ai)
    acc = doc["accessors"][ai]
    need(acc["componentType"] in CTYPES, "accessor %d: componentType" % ai)
    fmt, size = CTYPES[acc["componentType"]]
    ncomp = COMPONENTS[acc["type"]]
    bv = doc["bufferViews"][acc["bufferView"]]
    buf = buffers[bv["buffer"]]
    voff, vlen = bv.get("byteOffset", 0), bv["byteLength"]
    need(voff + vlen <= len(buf) and voff + vlen <= doc["buffers"][bv["buffer"]]["byteLength"],
         "bufferView %d outside its buffer" % acc["bufferView"])
    off = voff + acc.get("byteOffset", 0)
    nbytes = acc["count"] * ncomp * size
    need("byteStride" not in bv, "unexpected byteStride")
    need(acc.get("byteOffset", 0) + nbytes <= vlen, "accessor %d outside its bufferView" % ai)
    need(off % size == 0, "accessor %d misaligned" % ai)
    vals = struct.unpack_from("<%d%s" % (acc["count"] * ncomp, fmt), buf, off)
    return acc, vals


def load_gltf(path):
    path = Path(path)
    doc = json.loads(path.read_text(encoding="utf-8"))
    buffers = []
    for b in doc["buffers"]:
        uri = b["uri"]
        if uri.startswith("data:"):
            need(";base64," in uri, "data URI must be base64")
            data = base64.b64decode(uri.split(",", 1)[1])
        else:
            need("/" not in uri and "\\" not in uri, "external buffer must sit next to the .gltf")
            data = (path.parent / uri).read_bytes()
        need(len(data) >= b["byteLength"], "buffer shorter than byteLength")
        buffers.append(data)
    return doc, buffers


def check_mesh(doc, buffers, mi):
    """Returns (positions, triangles) after checking one mesh; solids must be closed."""
    mesh = doc["meshes"][mi]
    name = mesh.get("name", "mesh %d" % mi)
    pos_all, tris_all = [], []
    for prim in mesh["primitives"]:
        need(prim.get("mode", 4) == 4, "%s: mode must be 4" % name)
        attrs = prim["attributes"]
        pacc, p = read_accessor(doc, buffers, attrs["POSITION"])
        nacc, nv = read_accessor(doc, buffers, attrs["NORMAL"])
        iacc, ix = read_accessor(doc, buffers, prim["indices"])
        need(pacc["componentType"] == 5126 and pacc["type"] == "VEC3", "%s: POSITION must be float VEC3" % name)
        need(nacc["componentType"] == 5126 and nacc["type"] == "VEC3", "%s: NORMAL must be float VEC3" % name)
        need(iacc["componentType"] == 5125 and iacc["type"] == "SCALAR", "%s: indices must be uint32" % name)
        need(nacc["count"] == pacc["count"], "%s: NORMAL count" % name)
        need(all(math.isfinite(v) for v in p) and all(math.isfinite(v) for v in nv), "%s: non-finite" % name)
        for k in range(3):
            need(f32(pacc["min"][k]) == min(p[k::3]) and f32(pacc["max"][k]) == max(p[k::3]),
                 "%s: POSITION min/max mismatch on axis %d" % (name, k))
        for i in range(0, len(nv), 3):
            need(abs(math.sqrt(nv[i] ** 2 + nv[i + 1] ** 2 + nv[i + 2] ** 2) - 1.0) < 1e-4, "%s: normal not unit" % name)
        count = pacc["count"]
        need(len(ix) % 3 == 0 and len(ix) > 0, "%s: index count" % name)
        need(max(ix) < count, "%s: index out of range" % name)
        P = [(p[3 * i], p[3 * i + 1], p[3 * i + 2]) for i in range(count)]
        N = [(nv[3 * i], nv[3 * i + 1], nv[3 * i + 2]) for i in range(count)]
        base = len(pos_all)
        for t in range(0, len(ix), 3):
            a, b, c = ix[t], ix[t + 1], ix[t + 2]
            fn = cross(sub(P[b], P[a]), sub(P[c], P[a]))
            need(length(fn) > 1e-10, "%s: degenerate triangle %d" % (name, t // 3))
            need(dot(fn, add(add(N[a], N[b]), N[c])) > 0, "%s: triangle %d winds against its normals" % (name, t // 3))
            tris_all.append((base + a, base + b, base + c))
        pos_all.extend(P)
    if name not in OPEN_MESHES:
        # weld by position; a closed, consistently oriented surface uses every directed edge
        # exactly as often as its reverse
        weld, ids = {}, []
        for q in pos_all:
            key = (round(q[0] * 1e5), round(q[1] * 1e5), round(q[2] * 1e5))
            ids.append(weld.setdefault(key, len(weld)))
        edges = {}
        vol = 0.0
        for a, b, c in tris_all:
            wa, wb, wc = ids[a], ids[b], ids[c]
            for e in ((wa, wb), (wb, wc), (wc, wa)):
                edges[e] = edges.get(e, 0) + 1
            vol += dot(pos_all[a], cross(pos_all[b], pos_all[c])) / 6.0
        open_edges = sum(1 for (a, b), k in edges.items() if edges.get((b, a), 0) != k)
        need(open_edges == 0, "%s: not closed (%d unmatched edges)" % (name, open_edges))
        need(vol > 0, "%s: solid turned inside out (volume %g)" % (name, vol))
    return pos_all, tris_all


def validate_file(path, scene_name):
    doc, buffers = load_gltf(path)
    need(doc["asset"]["version"] == "2.0", "asset.version")
    nodes = doc["nodes"]
    names = [nd.get("name") for nd in nodes]
    need(all(isinstance(n, str) and n for n in names), "every node needs a name")
    need(len(set(names)) == len(names), "node names not unique")
    by_name = {n: i for i, n in enumerate(names)}
    parent = {}
    for i, nd in enumerate(nodes):
        for c in nd.get("children", ()):
            need(0 <= c < len(nodes) and c not in parent and c != i, "bad child %s of %s" % (c, names[i]))
            parent[c] = i
    roots = doc["scenes"][doc.get("scene", 0)]["nodes"]
    need(sorted(roots) == sorted(i for i in range(len(nodes)) if i not in parent), "scene roots")
    for i, nd in enumerate(nodes):
        if "rotation" in nd:
            need(abs(math.sqrt(sum(v * v for v in nd["rotation"])) - 1) < 1e-5, "%s: rotation not unit" % names[i])
        if "scale" in nd:
            need(all(is_num(v) and v > 0 for v in nd["scale"]), "%s: scale" % names[i])
    # world matrices
    world = {}

    def walk(i, m):
        world[i] = mat_mul(m, trs_matrix(nodes[i]))
        for c in nodes[i].get("children", ()):
            walk(c, world[i])
    for r in roots:
        walk(r, IDENTITY)
    need(len(world) == len(nodes), "node graph has cycles or unreachable nodes")
    # meshes
    mesh_data = [check_mesh(doc, buffers, mi) for mi in range(len(doc["meshes"]))]
    for i, nd in enumerate(nodes):
        if "mesh" in nd:
            need(0 <= nd["mesh"] < len(doc["meshes"]), "%s: mesh index" % names[i])
    # extras
    for i, nd in enumerate(nodes):
        ex = nd.get("extras", {})
        if "aofield" in ex:
            f = ex["aofield"]
            need(isinstance(f["res"], list) and len(f["res"]) == 3 and all(is_int(v) and 1 <= v <= 256 for v in f["res"]),
                 "%s: aofield res" % names[i])
            need(is_num(f["padding"]) and f["padding"] >= 0, "%s: aofield padding" % names[i])
        if "aodecal" in ex:
            d = ex["aodecal"]
            need(len(d["res"]) == 2 and all(is_int(v) and 1 <= v <= 1024 for v in d["res"]), "%s: aodecal res" % names[i])
            need(d["plane"] == "auto" or (len(d["plane"]) == 4 and all(is_num(v) for v in d["plane"])), "%s: plane" % names[i])
            need(is_num(d["height"]) and d["height"] > 0, "%s: aodecal height" % names[i])
            need("aofield" not in ex, "%s: both aofield and aodecal" % names[i])
    # cameras
    cams = doc.get("cameras", [])
    used = set()
    for i, nd in enumerate(nodes):
        if "camera" in nd:
            need(0 <= nd["camera"] < len(cams), "%s: camera index" % names[i])
            used.add(nd["camera"])
    need(used == set(range(len(cams))), "every camera must be referenced by a node")
    for c in cams:
        p = c["perspective"]
        need(c["type"] == "perspective" and 0 < p["yfov"] < math.pi and p["znear"] > 0 and p["zfar"] > p["znear"]
             and p["aspectRatio"] > 0, "camera %s" % c.get("name"))
    for cname in CAMERAS[scene_name]:
        need(cname in by_name and "camera" in nodes[by_name[cname]], "camera node %s missing" % cname)

    def tri_count(i):
        nd = nodes[i]
        n = len(mesh_data[nd["mesh"]][1]) if "mesh" in nd else 0
        return n + sum(tri_count(c) for c in nd.get("children", ()))

    def aabb(i):
        lo, hi = [math.inf] * 3, [-math.inf] * 3
        stack = [i]
        while stack:
            j = stack.pop()
            if "mesh" in nodes[j]:
                for q in mesh_data[nodes[j]["mesh"]][0]:
                    w = xform_point(world[j], q)
                    lo = [min(a, b) for a, b in zip(lo, w)]
                    hi = [max(a, b) for a, b in zip(hi, w)]
            stack.extend(nodes[j].get("children", ()))
        return lo, hi

    report = {"triangles": sum(tri_count(r) for r in roots), "per_node": {}, "views": {}}
    for r in roots:
        if "camera" not in nodes[r]:
            report["per_node"][names[r]] = tri_count(r)
    if scene_name == "street":
        validate_street(doc, nodes, by_name, world, aabb, tri_count, report)
    return report


def project(cam_node_world, cam, point):
    """NDC (x, y) and depth of a world point for a glTF perspective camera node."""
    m = cam_node_world
    eye = (m[3], m[7], m[11])
    d = sub(point, eye)
    # camera axes are the matrix columns (rotation only, no scale on camera nodes)
    x = dot(d, (m[0], m[4], m[8]))
    y = dot(d, (m[1], m[5], m[9]))
    z = dot(d, (m[2], m[6], m[10]))
    depth = -z
    p = cam["perspective"]
    t = math.tan(p["yfov"] / 2)
    return (x / depth / (t * p["aspectRatio"]), y / depth / t, depth)


def segment_hits_box(a, b, lo, hi):
    t0, t1 = 0.0, 1.0
    for k in range(3):
        d = b[k] - a[k]
        if abs(d) < 1e-12:
            if a[k] < lo[k] or a[k] > hi[k]:
                return False
            continue
        u0, u1 = (lo[k] - a[k]) / d, (hi[k] - a[k]) / d
        if u0 > u1:
            u0, u1 = u1, u0
        t0, t1 = max(t0, u0), min(t1, u1)
        if t0 > t1:
            return False
    return True


def validate_street(doc, nodes, by_name, world, aabb, tri_count, report):
    total = report["triangles"]
    need(40000 <= total <= 90000, "street: %d triangles, want 40,000..90,000" % total)
    need("Ground" in by_name and "extras" not in nodes[by_name["Ground"]], "street: Ground")
    for n in STATIC:
        need(n in by_name and "extras" not in nodes[by_name[n]], "street: static part %s" % n)
    for n in FIELDED:
        need(n in by_name and "aofield" in nodes[by_name[n]].get("extras", {}), "street: %s needs aofield" % n)
    for n in DECALS:
        ex = nodes[by_name[n]].get("extras", {}) if n in by_name else {}
        need("aodecal" in ex and "aofield" not in ex, "street: %s needs aodecal only" % n)
    boxes = {n: aabb(by_name[n]) for n in list(FIELDED) + list(DECALS) + list(STATIC)}
    report["boxes"] = boxes
    # props rest on their support and do not intersect anything else
    for n, support in list(FIELDED.items()) + list(DECALS.items()):
        lo, hi = boxes[n]
        need(abs(lo[1] - support) < 2e-3, "street: %s rests at y=%.4f, want %.2f" % (n, lo[1], support))
        for o in boxes:
            if o == n:
                continue
            olo, ohi = boxes[o]
            overlap = all(lo[k] < ohi[k] - 1e-4 and olo[k] < hi[k] - 1e-4 for k in range(3))
            need(not overlap, "street: %s intersects %s" % (n, o))
    # camera framing: every fielded prop's centre lies in the 16:9 frame of the two main views
    cams = doc["cameras"]
    for cname in ("StreetView", "Overview", "BenchCloseup"):
        ci = by_name[cname]
        cam = cams[nodes[ci]["camera"]]
        targets = list(FIELDED) + list(DECALS) if cname != "BenchCloseup" else ["Bench"]
        view = {}
        for n in targets:
            lo, hi = boxes[n]
            centre = tuple(0.5 * (a + b) for a, b in zip(lo, hi))
            x, y, depth = project(world[ci], cam, centre)
            eye = (world[ci][3], world[ci][7], world[ci][11])
            blockers = [o for o in FIELDED if o != n and segment_hits_box(eye, centre, *boxes[o])]
            view[n] = (x, y, depth, blockers)
            if n in FIELDED:
                need(depth > cam["perspective"]["znear"] and abs(x) < 1 and abs(y) < 1,
                     "street: %s centre outside %s (ndc %.2f, %.2f)" % (n, cname, x, y))
            if n in FIELDED and cname == "Overview":     # the overview shows every prop whole
                for corner in ((a, b, c) for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])):
                    cx, cy, cd = project(world[ci], cam, corner)
                    need(cd > 0 and abs(cx) < 1 and abs(cy) < 1, "street: %s not wholly inside Overview" % n)
        report["views"][cname] = view
    need(nodes[by_name["StreetView"]].get("camera") == 0, "street: camera 0 must be StreetView")


def validate(outdir, names):
    ok = True
    for name in names:
        path = Path(outdir) / name / (name + ".gltf")
        try:
            rep = validate_file(path, name)
        except (Invalid, KeyError, ValueError, TypeError, IndexError, OSError, struct.error) as e:
            print("%s: INVALID: %s: %s" % (path, type(e).__name__, e))
            ok = False
            continue
        print("%s: OK, %d triangles" % (path, rep["triangles"]))
        for n, t in rep["per_node"].items():
            print("  %-14s %7d" % (n, t))
        for cname, view in rep["views"].items():
            print("  camera %s: prop centres in NDC (x right, y up), depth, AABBs on the line of sight" % cname)
            for n, (x, y, depth, blockers) in view.items():
                print("    %-13s x %+.2f  y %+.2f  depth %5.2f m%s" % (
                    n, x, y, depth, ("  behind: " + ", ".join(blockers)) if blockers else ""))
    return 0 if ok else 1


# --------------------------------------------------------------------------------------------

def main(argv):
    args = list(argv)
    mode = "generate"
    for flag in ("--check", "--validate"):
        if flag in args:
            args.remove(flag)
            mode = flag[2:]
    if any(a in ("-h", "--help") for a in args):
        print(__doc__.strip())
        return 0
    bad = [a for a in args if a.startswith("-")]
    if bad:
        print("make_scenes.py: unknown option %s (see --help)" % bad[0], file=sys.stderr)
        return 2
    outdir = DEFAULT_OUT
    if args and args[0] not in SCENES:
        outdir = Path(args.pop(0))
    names = args or list(SCENES)
    unknown = [n for n in names if n not in SCENES]
    if unknown:
        print("make_scenes.py: unknown scene %s (have: %s)" % (unknown[0], ", ".join(SCENES)), file=sys.stderr)
        return 2
    if mode == "check":
        return check(outdir)
    if mode == "validate":
        return validate(outdir, names)
    generate(outdir, names)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
