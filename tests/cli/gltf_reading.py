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


def mesh_roots(doc):
    """Names of the default scene's root nodes whose subtree holds a mesh (unnamed: nodeN, as
    the loader names them)."""
    nodes = doc.get("nodes", [])

    def has_mesh(i):
        return "mesh" in nodes[i] or any(has_mesh(c) for c in nodes[i].get("children", []))

    scene = doc.get("scenes", [{}])[doc.get("scene", 0)]
    return [nodes[i].get("name", "node%d" % i) for i in scene.get("nodes", []) if has_mesh(i)]
