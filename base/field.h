// An AO field: a box in the object's space holding a volume of occlusion cones, and its two
// file forms (docs/formats.md): the lossless float EXR and the runtime RGBA8 `.aofield`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "base/box.h"

namespace aof {

inline constexpr int kFieldFormatVersion = 1;
inline constexpr int kMaxFieldRes = 256;

// How the field is brought to zero occlusion at its box faces (docs/formats.md).
enum class Boundary {
  Fade,  // the outer shell of voxels gets A = 0; the rest is untouched
  Max,   // the talk's remap: A' = (A - Amax_shell) / (1 - Amax_shell), clamped to [0, 1]
  None,  // no boundary treatment (the box may show as a seam)
};
std::string_view toString(Boundary b);
std::optional<Boundary> parseBoundary(std::string_view s);

struct FieldVolume {
  glm::ivec3 res{0};
  Box box;  // object space
  int cube = 0;
  Boundary boundary = Boundary::Fade;
  float shellMaxA = 0.0f;  // largest A on the outer shell before the boundary treatment
  std::string method;      // how it was baked: naive, raster, raycast
  // Per voxel, x fastest, then y, then z: xyz = cone axis (unit, object space; zero when the
  // voxel sees nothing), w = A, the occluded fraction of the hemisphere in [0, 1].
  std::vector<glm::vec4> voxels;

  size_t voxelCount() const { return static_cast<size_t>(res.x) * res.y * res.z; }
  size_t index(int x, int y, int z) const {
    return (static_cast<size_t>(z) * res.y + y) * res.x + x;
  }
  glm::dvec3 voxelSize() const { return box.size() / glm::dvec3(res); }
  glm::dvec3 voxelCenter(int x, int y, int z) const {
    return box.min + (glm::dvec3(x, y, z) + 0.5) * voxelSize();
  }
};

// Lossless EXR: width res.x, height res.y * res.z (slice z in rows [z*res.y, (z+1)*res.y),
// row y = 0 first), FLOAT channels R, G, B (axis) and A, plus header attributes.
void writeFieldExr(const FieldVolume& f, const std::filesystem::path& path);
FieldVolume readFieldExr(const std::filesystem::path& path);

// Runtime form: a 128-byte little-endian header, then RGBA8 voxels with rows padded to 16 bytes.
struct RuntimeFieldHeader {
  static constexpr char kMagic[8] = {'A', 'O', 'F', 'I', 'E', 'L', 'D', '\0'};
  static constexpr uint32_t kHeaderBytes = 128;
  glm::ivec3 res{0};
  uint32_t rowPitch = 0;    // bytes per row, a multiple of 16
  uint32_t slicePitch = 0;  // rowPitch * res.y
  uint32_t cube = 0;
  Boundary boundary = Boundary::Fade;
  glm::vec3 boxMin{0}, boxMax{0};
};

struct RuntimeField {
  RuntimeFieldHeader header;
  std::vector<uint8_t> texels;  // slicePitch * res.z bytes, the file's payload
  size_t offset(int x, int y, int z) const {
    return static_cast<size_t>(z) * header.slicePitch + static_cast<size_t>(y) * header.rowPitch +
           static_cast<size_t>(x) * 4;
  }
  const uint8_t* texel(int x, int y, int z) const { return texels.data() + offset(x, y, z); }
  uint8_t* texel(int x, int y, int z) { return texels.data() + offset(x, y, z); }
};

uint32_t runtimeRowPitch(int resX);
// Quantises: RGB = round((axis * 0.5 + 0.5) * 255), A = round(A * 255).
RuntimeField toRuntime(const FieldVolume& f);
std::vector<std::byte> encodeRuntimeField(const RuntimeField& f);
RuntimeField decodeRuntimeField(std::span<const std::byte> bytes, const std::string& name);
void writeRuntimeField(const RuntimeField& f, const std::filesystem::path& path);
RuntimeField readRuntimeField(const std::filesystem::path& path);

}  // namespace aof
