// Morton (Z-order) codes: sorting by them keeps what is near in space near in memory.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

namespace aof::bake {

constexpr uint32_t spreadBits(uint32_t v) {  // 10 bits -> every third bit
  v &= 1023u;
  v = (v | (v << 16)) & 0x030000FFu;
  v = (v | (v << 8)) & 0x0300F00Fu;
  v = (v | (v << 4)) & 0x030C30C3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

// The code of a point given in [0, 1]^3 (clamped), 10 bits per axis.
inline uint32_t mortonCode(const glm::dvec3& unit) {
  const glm::dvec3 u = glm::clamp(unit, 0.0, 1.0) * 1023.0;
  return spreadBits(static_cast<uint32_t>(u.x)) | (spreadBits(static_cast<uint32_t>(u.y)) << 1) |
         (spreadBits(static_cast<uint32_t>(u.z)) << 2);
}

}  // namespace aof::bake
