// The fields an apply uses: each baked field placed by its node's world transform in the
// scene being rendered (so a moved, rotated or scaled instance carries its field along).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "base/field.h"
#include "base/scene.h"

namespace aof::apply {

enum class FieldFormat { Rgba8, Float };  // the runtime .aofield, or the lossless EXR

struct FieldInstance {
  std::string node;
  int nodeIndex = -1;
  glm::dmat4 worldFromObject{1.0};
  glm::dmat4 objectFromWorld{1.0};
  Box box;  // object space
  glm::ivec3 res{0};
  FieldFormat format = FieldFormat::Rgba8;
  RuntimeField rgba8;              // when format == Rgba8
  std::vector<glm::vec4> voxels;   // when format == Float: axis, A (x fastest)
  std::vector<uint8_t> isSelf;     // per scene node: 1 when the node lies in this field's subtree
  size_t bytes = 0;                // texture bytes at run time

  glm::dvec3 voxelSize() const { return box.size() / glm::dvec3(res); }
  // World box corners' bounds, for culling.
  Box worldBounds() const { return box.transformed(worldFromObject); }
};

struct FieldSet {
  std::vector<FieldInstance> fields;
};

// Reads DIR/manifest.json and each field it lists.  Every field's node must exist in the
// scene with the same object-space geometry it was baked from; otherwise aof::Error says
// the directory does not match the scene.
FieldSet loadFieldSet(const Scene& scene, const std::filesystem::path& dir, FieldFormat format);

}  // namespace aof::apply
