// An AO decal: the planar variant of a field (NOTES.md, "AO decals").  A rectangle on the
// plane the object rests on holds, per texel, the occlusion the object casts onto a receiver
// facing away from the plane at four heights above it.  Two file forms (docs/formats.md):
// the lossless float EXR and the runtime DXT5/BC3 `.aodecal`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "base/field.h"

namespace aof {

inline constexpr int kDecalFormatVersion = 1;
inline constexpr int kMinDecalRes = 4;
inline constexpr int kMaxDecalRes = 1024;
inline constexpr int kDecalLayers = 4;

// Decal space (s, t, w): s and t run 0..1 across the texture, w is the height above the
// plane as a fraction of the decal's height.  Layer k holds the occlusion at w = k / 4; at
// w = 1 the occlusion is 0 by construction, so the region's top has no seam.
inline constexpr double kDecalLayerHeight[kDecalLayers] = {0.0, 0.25, 0.5, 0.75};
// Receivers slightly below the plane (depth precision, an object sunk into the ground) are
// still covered: the plane layer's occlusion fades to 0 over this depth below the plane.
inline constexpr double kDecalBelow = 0.25;
// Channel of each layer in both file forms: the plane itself, the layer that matters most,
// goes to alpha, which DXT5 stores with 8-bit endpoints and 8 levels.
inline constexpr int kDecalLayerChannel[kDecalLayers] = {3, 0, 1, 2};

struct DecalFrame {        // in the object's space
  glm::dvec3 origin{0.0};  // (s, t, w) = (0, 0, 0)
  glm::dvec3 u{1, 0, 0};   // s from 0 to 1
  glm::dvec3 v{0, 0, 1};   // t from 0 to 1
  glm::dvec3 n{0, 1, 0};   // w from 0 to 1: the plane's normal times the decal's height
  glm::dmat4 objectFromDecal() const;
};

struct DecalImage {
  glm::ivec2 res{0};
  DecalFrame frame;
  Boundary boundary = Boundary::Fade;
  float edgeMax =
      0.0f;  // largest occlusion on the outer ring of texels before the boundary treatment
  std::string method;  // how it was baked
  // Per texel, x (s) fastest, then y (t); component k = the occlusion of layer k.
  std::vector<glm::vec4> layers;

  size_t texelCount() const { return static_cast<size_t>(res.x) * res.y; }
  size_t index(int x, int y) const { return static_cast<size_t>(y) * res.x + x; }
};

// Lossless EXR: width res.x, height res.y (row y = t index), FLOAT channels R, G, B, A
// holding the layers as kDecalLayerChannel says, plus header attributes.
void writeDecalExr(const DecalImage& d, const std::filesystem::path& path);
DecalImage readDecalExr(const std::filesystem::path& path);

// Runtime form: a 128-byte little-endian header, then DXT5 (BC3) blocks of 4x4 texels,
// 16 bytes each, blocks row by row; a partial block at the right or bottom edge repeats
// the edge texels.
struct RuntimeDecalHeader {
  static constexpr char kMagic[8] = {'A', 'O', 'D', 'E', 'C', 'A', 'L', '\0'};
  static constexpr uint32_t kHeaderBytes = 128;
  static constexpr uint32_t kBlockBytes = 16;
  glm::ivec2 res{0};
  glm::ivec2 blocks{0};
  Boundary boundary = Boundary::Fade;
  glm::vec3 origin{0}, u{0}, v{0}, n{0};
  DecalFrame frame() const;
};

struct RuntimeDecal {
  RuntimeDecalHeader header;
  std::vector<uint8_t> blocks;  // blocks.x * blocks.y * 16 bytes, the file's payload
  const uint8_t* block(int bx, int by) const {
    return blocks.data() +
           (static_cast<size_t>(by) * header.blocks.x + bx) * RuntimeDecalHeader::kBlockBytes;
  }
};

// Encodes with libsquish (iterative cluster fit); the layers are quantised to bytes first.
RuntimeDecal toRuntime(const DecalImage& d);
// Decodes every block with libsquish: RGBA8 per texel, x fastest, channels as in the file.
std::vector<glm::u8vec4> decodeDecalTexels(const RuntimeDecal& d);
std::vector<std::byte> encodeRuntimeDecal(const RuntimeDecal& d);
RuntimeDecal decodeRuntimeDecal(std::span<const std::byte> bytes, const std::string& name);
void writeRuntimeDecal(const RuntimeDecal& d, const std::filesystem::path& path);
RuntimeDecal readRuntimeDecal(const std::filesystem::path& path);

}  // namespace aof
