// The one way the EXR readers and writers point OpenEXR at a float plane.
#pragma once

#include <cstddef>
#include <cstdint>

#include <ImathBox.h>
#include <ImfFrameBuffer.h>

namespace aof {

// The slice of a float plane that holds a data window row by row from its first pixel.
// OpenEXR reads pixel (x, y) at base + x * 4 + y * 4 * width, so the base lies before the
// plane by the window's origin. The offset is taken in unsigned integer arithmetic: for a
// window far from (0, 0) a pointer subtraction would overflow, which is undefined behaviour
// (tests/fuzz/fuzz_gbuffer_exr found one).
inline Imf::Slice floatSlice(float* plane, std::int64_t width, const Imath::Box2i& window) {
  const std::int64_t offset =
      (static_cast<std::int64_t>(window.min.x) + static_cast<std::int64_t>(window.min.y) * width) *
      static_cast<std::int64_t>(sizeof(float));
  const std::uintptr_t base =
      reinterpret_cast<std::uintptr_t>(plane) - static_cast<std::uintptr_t>(offset);
  return Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(base), sizeof(float),
                    sizeof(float) * static_cast<std::size_t>(width));
}

}  // namespace aof
