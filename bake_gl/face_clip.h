// A point seen from a voxel through the six faces of its cubemap, as the raster bake's CPU
// cull needs it: per face, the outcode of the point's clip position and, where the point lies
// in front of the face, its position in the face's tile in pixels (samples at i + 0.5).
// `clipOutcodes` is the plain statement; `clipOutcodesSse` computes the same bits and the same
// floats four faces to a register (tested against it in face_clip_test.cpp).
#pragma once

#include <array>
#include <cstdint>

#include <glm/glm.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aof::bake {

// A cube face's right, up and forward as signed coordinate axes, as cubeFaces() has them
// (matchesCubeFaces checks it): each of the face camera's dot products is then one signed
// component, exactly as glm::dot with the axis vector rounds it.
struct FaceAxes {
  int right, up, forward;
  float rightSign, upSign, forwardSign;
};
inline constexpr std::array<FaceAxes, 6> kFaceAxes{{{2, 1, 0, 1.0f, 1.0f, 1.0f},
                                                    {2, 1, 0, -1.0f, 1.0f, -1.0f},
                                                    {0, 2, 1, -1.0f, -1.0f, 1.0f},
                                                    {0, 2, 1, -1.0f, 1.0f, -1.0f},
                                                    {0, 1, 2, -1.0f, 1.0f, 1.0f},
                                                    {0, 1, 2, 1.0f, 1.0f, -1.0f}}};

bool matchesCubeFaces(const std::array<FaceAxes, 6>& axes);

// Clip position of p (relative to the eye) in face f's camera: the perspective projection
// whose depth row is (depthA, depthB) (depth_range.h).
inline glm::vec4 clipPosition(int f, const glm::vec3& p, float depthA, float depthB) {
  const FaceAxes& a = kFaceAxes[f];
  const float depth = a.forwardSign * p[a.forward];
  return {a.rightSign * p[a.right], a.upSign * p[a.up], -depthA * depth + depthB, depth};
}

// p's position in face f's tile, in pixels, where p lies in front of the face (w > 0).
inline glm::vec2 tilePosition(int f, const glm::vec3& p, float halfTile) {
  const FaceAxes& a = kFaceAxes[f];
  const float w = a.forwardSign * p[a.forward];
  return (glm::vec2(a.rightSign * p[a.right], a.upSign * p[a.up]) / w + 1.0f) * halfTile;
}

// Outcode bits per face, face f's at kOutcodeBits * f: left, right, below, above, behind.
inline constexpr int kOutcodeBits = 5;
inline constexpr uint32_t kBehind = 16u;

// The six outcodes of p and, for each face p lies in front of (w > 0), tile[f] =
// tilePosition(f, p, halfTile); tile[f] of a face p is behind is left as it was.
inline uint32_t clipOutcodes(const glm::vec3& p, float halfTile, glm::vec2* tile) {
  uint32_t code = 0;
  for (int f = 0; f < 6; ++f) {
    const FaceAxes& a = kFaceAxes[f];
    const float x = a.rightSign * p[a.right], y = a.upSign * p[a.up],
                w = a.forwardSign * p[a.forward];
    const uint32_t outside = (x < -w ? 1u : 0u) | (x > w ? 2u : 0u) | (y < -w ? 4u : 0u) |
                             (y > w ? 8u : 0u) | (w <= 0.0f ? kBehind : 0u);
    code |= outside << (kOutcodeBits * f);
    if (w > 0.0f) tile[f] = tilePosition(f, p, halfTile);
  }
  return code;
}

#if defined(__SSE2__)
namespace detail {
// Bit f of a 4-bit mask moved to bit kOutcodeBits * f.
inline constexpr std::array<uint32_t, 16> kSpreadFaces = [] {
  std::array<uint32_t, 16> t{};
  for (uint32_t m = 0; m < 16; ++m)
    for (uint32_t f = 0; f < 4; ++f)
      if (m >> f & 1u) t[m] |= 1u << (kOutcodeBits * f);
  return t;
}();
}  // namespace detail

// clipOutcodes with faces 0-3 in one register and 4-5 in a second. Every tile[f] is written,
// those of faces p is behind with meaningless values (never read: a triangle is tested in a
// face's tile only when all its corners are in front). Faces 0-3 take x, y, w from
// (z, -z, -x, -x), (y, y, -z, z), (x, -x, y, -y); faces 4-5 from (-x, x), (y, y), (z, -z)
// (kFaceAxes); the negations are sign flips, as the scalar product with -1 is.
inline uint32_t clipOutcodesSse(const glm::vec3& p, float halfTile, glm::vec2* tile) {
  const __m128 sign = _mm_set1_ps(-0.0f);
  const __m128 x03 = _mm_set_ps(-p.x, -p.x, -p.z, p.z), y03 = _mm_set_ps(p.z, -p.z, p.y, p.y),
               w03 = _mm_set_ps(-p.y, p.y, -p.x, p.x);
  const __m128 x45 = _mm_set_ps(0.0f, 0.0f, p.x, -p.x), y45 = _mm_set_ps(0.0f, 0.0f, p.y, p.y),
               w45 = _mm_set_ps(1.0f, 1.0f, -p.z, p.z);  // lanes 2, 3: in front, inside
  auto outcodes = [&](__m128 x, __m128 y, __m128 w) {
    const __m128 minusW = _mm_xor_ps(w, sign);
    const int left = _mm_movemask_ps(_mm_cmplt_ps(x, minusW)),
              right = _mm_movemask_ps(_mm_cmpgt_ps(x, w)),
              below = _mm_movemask_ps(_mm_cmplt_ps(y, minusW)),
              above = _mm_movemask_ps(_mm_cmpgt_ps(y, w)),
              behind = _mm_movemask_ps(_mm_cmple_ps(w, _mm_setzero_ps()));
    return detail::kSpreadFaces[left] | detail::kSpreadFaces[right] << 1 |
           detail::kSpreadFaces[below] << 2 | detail::kSpreadFaces[above] << 3 |
           detail::kSpreadFaces[behind] << 4;
  };
  const uint32_t code = outcodes(x03, y03, w03) | outcodes(x45, y45, w45) << (4 * kOutcodeBits);
  const __m128 one = _mm_set1_ps(1.0f), half = _mm_set1_ps(halfTile);
  const __m128 u03 = _mm_mul_ps(_mm_add_ps(_mm_div_ps(x03, w03), one), half),
               v03 = _mm_mul_ps(_mm_add_ps(_mm_div_ps(y03, w03), one), half),
               u45 = _mm_mul_ps(_mm_add_ps(_mm_div_ps(x45, w45), one), half),
               v45 = _mm_mul_ps(_mm_add_ps(_mm_div_ps(y45, w45), one), half);
  float* out = &tile[0].x;
  _mm_storeu_ps(out, _mm_unpacklo_ps(u03, v03));
  _mm_storeu_ps(out + 4, _mm_unpackhi_ps(u03, v03));
  _mm_storeu_ps(out + 8, _mm_unpacklo_ps(u45, v45));
  return code;
}
#endif

// The fastest of the two this build has.
inline uint32_t clipOutcodesFast(const glm::vec3& p, float halfTile, glm::vec2* tile) {
#if defined(__SSE2__)
  return clipOutcodesSse(p, halfTile, tile);
#else
  return clipOutcodes(p, halfTile, tile);
#endif
}

}  // namespace aof::bake
