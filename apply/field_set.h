// The fields an apply uses: each baked field placed by its node's world transform in the
// scene being rendered (so a moved, rotated or scaled instance carries its field along).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "base/decal.h"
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
  RuntimeField rgba8;             // when format == Rgba8
  std::vector<glm::vec4> voxels;  // when format == Float: axis, A (x fastest)
  std::vector<uint8_t> isSelf;    // per scene node: 1 when the node lies in this field's subtree
  size_t bytes = 0;               // texture bytes at run time

  glm::dvec3 voxelSize() const { return box.size() / glm::dvec3(res); }
  // World box corners' bounds, for culling.
  Box worldBounds() const { return box.transformed(worldFromObject); }
};

// A baked decal placed by its node's world transform.  Decal space (s, t, w) is described in
// base/decal.h; the region it covers is s, t in [0, 1] and w in [-kDecalBelow, 1].
struct DecalInstance {
  std::string node;
  int nodeIndex = -1;
  glm::dmat4 worldFromDecal{1.0};
  glm::dmat4 decalFromWorld{1.0};
  glm::dvec3 planeNormal{0, 1, 0};  // world space, unit, pointing to the side the layers are on
  glm::ivec2 res{0};
  FieldFormat format = FieldFormat::Rgba8;
  RuntimeDecal dxt5;                // when format == Rgba8: the blocks as stored
  std::vector<glm::u8vec4> texels;  // when format == Rgba8: the blocks decoded (channels as stored)
  std::vector<glm::vec4> layers;    // when format == Float: per texel, layer k in component k
  std::vector<uint8_t> isSelf;      // per scene node: 1 when the node lies in this decal's subtree
  size_t bytes = 0;                 // texture bytes at run time

  Box worldBounds() const;
};

struct FieldSet {
  std::vector<FieldInstance> fields;
  std::vector<DecalInstance> decals;
};

// Reads DIR/manifest.json and each field and decal it lists.  Every field's node must exist in the
// scene with the same object-space geometry it was baked from; otherwise aof::Error says
// the directory does not match the scene.
FieldSet loadFieldSet(const Scene& scene, const std::filesystem::path& dir, FieldFormat format);

}  // namespace aof::apply
