"""A minimal glTF 2.0 writer for the CLI tests: meshes from raw positions and indices,
nodes with transforms and extras, optional deliberate damage."""
import base64
import json
import math
import struct


def uv_sphere(r=1.0, c=(0.0, 0.0, 0.0), nu=48, nv=24):
    pos, idx = [], []
    for j in range(nv + 1):
        th = math.pi * j / nv
        for i in range(nu + 1):
            ph = 2 * math.pi * i / nu
            pos.append((c[0] + r * math.sin(th) * math.cos(ph), c[1] + r * math.cos(th),
                        c[2] + r * math.sin(th) * math.sin(ph)))
    for j in range(nv):
        for i in range(nu):
            a = j * (nu + 1) + i
            b = a + nu + 1
            idx += [a, a + 1, b, a + 1, b + 1, b]
    return pos, idx


def quad(half=10.0, y=0.0):
    return [(-half, y, -half), (half, y, -half), (half, y, half), (-half, y, half)], [0, 2, 1, 0, 3, 2]


def document(meshes, extra_nodes=(), raw_index_bytes=None):
    """meshes: list of dicts {name, pos, idx, extras?, node?: {translation, rotation, scale}}."""
    blob = bytearray()
    views, accessors, gmeshes, nodes = [], [], [], []

    def view(data):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob.extend(data)
        return len(views) - 1

    for m in meshes:
        flat = [v for p in m["pos"] for v in p]
        finite = [v for v in flat if v == v and abs(v) != float("inf")]
        vp = view(struct.pack("<%df" % len(flat), *flat))
        vi = view(raw_index_bytes if raw_index_bytes is not None else struct.pack("<%dI" % len(m["idx"]), *m["idx"]))
        accessors.append({"bufferView": vp, "componentType": 5126, "count": len(m["pos"]), "type": "VEC3",
                          "min": [min(finite[k::3]) for k in range(3)], "max": [max(finite[k::3]) for k in range(3)]})
        accessors.append({"bufferView": vi, "componentType": 5125, "count": len(m["idx"]), "type": "SCALAR"})
        gmeshes.append({"name": m["name"], "primitives": [{"attributes": {"POSITION": len(accessors) - 2},
                                                            "indices": len(accessors) - 1}]})
        node = {"name": m["name"], "mesh": len(gmeshes) - 1}
        node.update(m.get("node", {}))
        if m.get("extras") is not None:
            node["extras"] = m["extras"]
        nodes.append(node)
    nodes.extend(extra_nodes)
    return {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}],
            "nodes": nodes, "meshes": gmeshes, "accessors": accessors, "bufferViews": views,
            "buffers": [{"byteLength": len(blob),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}]}


def write(path, doc):
    with open(path, "w") as f:
        json.dump(doc, f)


def glb_bytes(doc, blob):
    """A GLB of the document and its binary chunk (each padded to 4 bytes)."""
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    blob = bytes(blob) + b"\0" * (-len(blob) % 4)
    return (struct.pack("<4sII", b"glTF", 2, 28 + len(js) + len(blob)) + struct.pack("<I4s", len(js), b"JSON") +
            js + struct.pack("<I4s", len(blob), b"BIN\0") + blob)


def write_glb(path, doc, blob):
    with open(path, "wb") as f:
        f.write(glb_bytes(doc, blob))


def sphere_scene(res=(6, 6, 6), padding=1.0):
    pos, idx = uv_sphere(1.0, (0.0, 2.0, 0.0))
    gp, gi = quad()
    return document([{"name": "Sphere", "pos": pos, "idx": idx, "extras": {"aofield": {"res": list(res), "padding": padding}}},
                     {"name": "Ground", "pos": gp, "idx": gi}])
