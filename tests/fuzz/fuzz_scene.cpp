// libFuzzer target: the glTF / GLB loading path (tinygltf, then the project's validation) and
// everything a loaded scene offers to the later stages.  Only aof::Error may escape a load:
// any other exception, a crash or a sanitizer report is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "base/error.h"
#include "base/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  try {
    // A base directory that does not exist: relative URIs resolve to nothing.
    const aof::Scene scene =
        aof::Scene::loadFromMemory(bytes, "fuzz.gltf", "/nonexistent/aofield-fuzz");
    const aof::TriangleMesh world = scene.worldGeometry();
    for (uint32_t i : world.indices)
      if (i >= world.positions.size()) __builtin_trap();  // the loader promised valid indices
    (void)scene.worldBounds();
    for (size_t i = 0; i < scene.nodes().size() && i < 64; ++i) {
      const aof::TriangleMesh sub = scene.objectGeometry(static_cast<int>(i));
      (void)sub.bounds();
      (void)scene.isInSubtree(static_cast<int>(i), 0);
      (void)scene.isInObject(static_cast<int>(i), 0);
    }
    for (const aof::CameraDef& c : scene.cameras())
      if (!(c.yfov > 0)) __builtin_trap();
  } catch (const aof::Error&) {
  }
  return 0;
}
