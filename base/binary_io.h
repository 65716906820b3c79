// Little-endian fields of the runtime file headers (.aofield, .aodecal) and the byte
// quantisation both use.  The project only targets little-endian hosts (x86-64, and the
// PS3's files are produced here), so a field is its host bytes.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace aof {

template <class T>
void putLE(std::vector<std::byte>& out, size_t offset, T v) {
  std::memcpy(out.data() + offset, &v, sizeof(T));
}

template <class T>
T getLE(std::span<const std::byte> in, size_t offset) {
  T v;
  std::memcpy(&v, in.data() + offset, sizeof(T));
  return v;
}

// round(v * 255) for v in [0, 1]; NaN and negatives give 0, values above 1 give 255.
inline uint8_t unorm8(float v) {
  if (!(v > 0.0f)) return 0;
  if (v >= 1.0f) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

}  // namespace aof
