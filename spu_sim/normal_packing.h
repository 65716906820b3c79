// The G-buffer normal in main memory: octahedral mapping (Cigolle et al., "A Survey of
// Efficient Representations for Independent Unit Vectors", JCGT 2014) stored as two 16-bit
// snorm values in one 32-bit word, x in the low half, y in the high half. 4 bytes per
// normal instead of 12; the encoder picks the best of four roundings, and the angular error
// stays below 5e-5 rad (engine_tests/kernels_enginetest.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "spu_sim/simd_math.h"

namespace aof::spu {

inline constexpr float kSnorm16Max = 32767.0f;

// The unit vector a packed word decodes to (in double, as the kernel does in float).
inline void decodeOctahedral(std::uint32_t word, double out[3]) {
  double x = static_cast<std::int16_t>(word & 0xffff) / double{kSnorm16Max};
  double y = static_cast<std::int16_t>(word >> 16) / double{kSnorm16Max};
  const double z = 1.0 - std::abs(x) - std::abs(y);
  const double t = std::max(-z, 0.0);
  x -= std::copysign(t, x);
  y -= std::copysign(t, y);
  const double length = std::sqrt(x * x + y * y + z * z);
  out[0] = x / length;
  out[1] = y / length;
  out[2] = z / length;
}

// Host side (prepare): a vector of any length > 0 to the packed word that decodes closest
// to its direction (of the four roundings of the octahedral coordinates).
inline std::uint32_t encodeOctahedral(double x, double y, double z) {
  const double l1 = std::abs(x) + std::abs(y) + std::abs(z);
  double u = x / l1, v = y / l1;
  if (z < 0) {
    const double fu = (1.0 - std::abs(v)) * (u >= 0 ? 1.0 : -1.0);
    const double fv = (1.0 - std::abs(u)) * (v >= 0 ? 1.0 : -1.0);
    u = fu;
    v = fv;
  }
  auto snorm = [](double q) {
    const double c = std::clamp(q, -double{kSnorm16Max}, double{kSnorm16Max});
    return static_cast<std::uint32_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(c)));
  };
  const double qu = u * kSnorm16Max, qv = v * kSnorm16Max;
  const double length = std::sqrt(x * x + y * y + z * z);
  std::uint32_t best = 0;
  double bestDot = -2.0;
  for (double cu : {std::floor(qu), std::ceil(qu)})
    for (double cv : {std::floor(qv), std::ceil(qv)}) {
      const std::uint32_t word = snorm(cu) | (snorm(cv) << 16);
      double n[3];
      decodeOctahedral(word, n);
      const double dot = (n[0] * x + n[1] * y + n[2] * z) / length;
      if (dot > bestDot) bestDot = dot, best = word;
    }
  return best;
}

template <class M>
struct Vec3 {
  typename M::f4 x, y, z;
};

// Kernel side: 4 packed words to 4 unit normals.
template <class M>
Vec3<M> decodeOctahedral(M& m, const MathConstants<M>& k, const typename M::f4& inverseSnormMax,
                         const typename M::u4& packed) {
  const auto word = m.asI4(packed);
  auto x = m.mul(m.convtf(m.sr(m.sl(word, 16), 16)), inverseSnormMax);
  auto y = m.mul(m.convtf(m.sr(word, 16)), inverseSnormMax);
  const auto z = m.sub(m.sub(k.one, absolute(m, k, x)), absolute(m, k, y));
  // Below the equator the folded triangles unfold: x -= copysign(max(-z, 0), x).
  const auto t = m.max(m.sub(k.zero, z), k.zero);
  x = m.sub(x, m.asF4(m.bitOr(m.asU4(t), m.bitAnd(m.asU4(x), k.sign))));
  y = m.sub(y, m.asF4(m.bitOr(m.asU4(t), m.bitAnd(m.asU4(y), k.sign))));
  const auto inverseLength = reciprocalSqrt(m, k, m.madd(x, x, m.madd(y, y, m.mul(z, z))));
  return {m.mul(x, inverseLength), m.mul(y, inverseLength), m.mul(z, inverseLength)};
}

}  // namespace aof::spu
