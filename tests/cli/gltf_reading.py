"""Reading what the CLI tests and scripts/bench-models need from a glTF or GLB file."""
import json
import struct


def gltf_json(path):
    """The JSON document of a .gltf, or of a .glb's first chunk."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        length = struct.unpack_from("<I", data, 12)[0]
        return json.loads(data[20:20 + length])
    return json.loads(data)


def glb_parts(path):
    """A .glb's JSON document and its binary chunk (b"" when it has none)."""
    with open(path, "rb") as f:
        data = f.read()
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + length])
    at = 20 + (length + 3) // 4 * 4
    if at + 8 > len(data):
        return doc, b""
    blob_length = struct.unpack_from("<I", data, at)[0]
    return doc, data[at + 8:at + 8 + blob_length]


def mesh_roots(doc):
    """Names of the default scene's root nodes whose subtree holds a mesh (unnamed: nodeN, as
    the loader names them)."""
    nodes = doc.get("nodes", [])

    def has_mesh(i):
        return "mesh" in nodes[i] or any(has_mesh(c) for c in nodes[i].get("children", []))

    scene = doc.get("scenes", [{}])[doc.get("scene", 0)]
    return [nodes[i].get("name", "node%d" % i) for i in scene.get("nodes", []) if has_mesh(i)]
