"""The real glTF models in ../shared/assets/gltf (tests and benchmarks only; never copied into
the repository): each loads, bakes and applies.  Skips cleanly when the folder is absent."""
import json
import os
import shutil
import struct
import subprocess
import tempfile
import unittest

from gltf_reading import gltf_json, mesh_roots

AOFIELD = os.environ["AOFIELD"]
ASSETS = os.path.join(os.environ.get("AOFIELD_SHARED_DIR", ""), "assets", "gltf")
MODELS = ["Box.glb", "BoxTextured.glb", "Duck.glb", "Bench_1.glb", "Houseplant_3.glb", "CesiumMilkTruck.glb",
          "Fox.glb", "Avocado/Avocado.gltf", "Suzanne/Suzanne.gltf", "WaterBottle/WaterBottle.gltf",
          "Lantern/Lantern.gltf", "FlightHelmet/FlightHelmet.gltf", "kenney/character.glb",
          "kenney-racing/vehicle-truck-red.glb", "kenney/building-small-a.glb"]


@unittest.skipUnless(os.path.isdir(ASSETS), "needs ../shared/assets/gltf (real models); not present here")
class RealModels(unittest.TestCase):
    def test_every_model_bakes_and_applies(self):
        for model in MODELS:
            path = os.path.join(ASSETS, model)
            if not os.path.exists(path):
                continue
            with self.subTest(model=model), tempfile.TemporaryDirectory() as d:
                roots = mesh_roots(gltf_json(path))
                self.assertTrue(roots, model)
                args = [AOFIELD, "bake", path, "-o", os.path.join(d, "f"), "--res", "4,4,4", "--cube", "8", "--quiet"]
                for name in roots[:2]:
                    args += ["--object", name]
                r = subprocess.run(args, capture_output=True, text=True, timeout=600)
                self.assertEqual(r.returncode, 0, r.stderr)
                with open(os.path.join(d, "f", "manifest.json")) as f:
                    manifest = json.load(f)
                for entry in manifest["objects"]:
                    with open(os.path.join(d, "f", entry["files"]["runtime"]), "rb") as f:
                        data = f.read()
                    self.assertEqual(len(data), 128 + 16 * 4 * 4)
                g = os.path.join(d, "g.exr")
                r = subprocess.run([AOFIELD, "gbuffer", path, "--camera", "eye=3,3,3;target=0,0,0;up=0,1,0;fov=60",
                                    "--size", "64x36", "-o", g], capture_output=True, text=True, timeout=300)
                self.assertEqual(r.returncode, 0, r.stderr)
                r = subprocess.run([AOFIELD, "apply", path, "--gbuffer", g, "--fields", os.path.join(d, "f"),
                                    "-o", os.path.join(d, "ao.exr")], capture_output=True, text=True, timeout=300)
                self.assertEqual(r.returncode, 0, r.stderr)

    @unittest.skipUnless(shutil.which("draco_transcoder"), "needs draco_transcoder (Debian package draco)")
    def test_draco_compressed_models_bake_as_their_sources(self):
        # Each GLB model through Draco's own transcoder (14-bit positions; the .gltf models'
        # textures are not shipped, and the transcoder will not write them without), baked by
        # ray casting, so that only the geometry is compared: the occlusion within 2/255 of the
        # source's (at most 1 measured on all ten models).
        for model in [m for m in MODELS if m.endswith(".glb")]:
            path = os.path.join(ASSETS, model)
            if not os.path.exists(path):
                continue
            with self.subTest(model=model), tempfile.TemporaryDirectory() as d:
                packed = os.path.join(d, "draco.glb")
                t = subprocess.run(["draco_transcoder", "-i", path, "-o", packed, "-qp", "14"],
                                   capture_output=True, text=True, timeout=300)
                self.assertEqual(t.returncode, 0, t.stdout + t.stderr)
                self.assertIn("KHR_draco_mesh_compression", gltf_json(packed)["extensionsRequired"])
                outs = []
                for source in (path, packed):
                    out = os.path.join(d, "f%d" % len(outs))
                    args = [AOFIELD, "bake", source, "-o", out, "--res", "6,6,6", "--cube", "16",
                            "--method", "raycast", "--quiet"]
                    for name in mesh_roots(gltf_json(path))[:2]:
                        args += ["--object", name]
                    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
                    self.assertEqual(r.returncode, 0, r.stderr)
                    outs.append(out)
                with open(os.path.join(outs[0], "manifest.json")) as f:
                    entries = json.load(f)["objects"]
                for entry in entries:
                    a, b = (occlusion(os.path.join(out, entry["files"]["runtime"])) for out in outs)
                    self.assertEqual(len(a), len(b))
                    self.assertLessEqual(max(abs(x - y) for x, y in zip(a, b)), 2, entry["node"])


def occlusion(runtime_field):
    """The A byte of every voxel of a .aofield (docs/formats.md)."""
    with open(runtime_field, "rb") as f:
        data = f.read()
    rx, ry, rz, pitch = struct.unpack_from("<4I", data, 16)
    return [data[128 + (z * ry + y) * pitch + 4 * x + 3] for z in range(rz) for y in range(ry) for x in range(rx)]


if __name__ == "__main__":
    unittest.main()
