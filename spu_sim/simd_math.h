// Elementary functions for the kernels, in the SIMD layer's operations only: reciprocal and
// reciprocal square root as the SPU estimate plus one Newton-Raphson step, square root from
// the latter, and polynomial acos and atan. Branch-free; the constants are made once per
// kernel (hoisted) and passed in, so a loop pays for them once.
#pragma once

#include <cstdint>

namespace aof::spu {

template <class M>
struct MathConstants {
  using f4 = typename M::f4;
  using u4 = typename M::u4;

  explicit MathConstants(M& m)
      : zero(m.splats(0.0f)),
        half(m.splats(0.5f)),
        one(m.splats(1.0f)),
        two(m.splats(2.0f)),
        minusOne(m.splats(-1.0f)),
        tiny(m.splats(1e-30f)),
        halfPi(m.splats(1.57079632679f)),
        pi(m.splats(3.14159265359f)),
        invPi(m.splats(0.318309886184f)),
        magnitude(m.splats(std::uint32_t{0x7fffffff})),
        sign(m.splats(std::uint32_t{0x80000000})),
        acos0(m.splats(1.5707288f)),
        acos1(m.splats(-0.2121144f)),
        acos2(m.splats(0.0742610f)),
        acos3(m.splats(-0.0187293f)),
        atan1(m.splats(0.9998660f)),
        atan3(m.splats(-0.3302995f)),
        atan5(m.splats(0.1801410f)),
        atan7(m.splats(-0.0851330f)),
        atan9(m.splats(0.0208351f)) {}

  f4 zero, half, one, two, minusOne, tiny, halfPi, pi, invPi;
  u4 magnitude, sign;
  // Abramowitz & Stegun 4.4.45: acos(x) = sqrt(1 - x) (a0 + a1 x + a2 x^2 + a3 x^3) on
  // [0, 1], |error| <= 6.7e-5 rad.
  f4 acos0, acos1, acos2, acos3;
  // Abramowitz & Stegun 4.4.49: atan(x) = x (c1 + c3 x^2 + ... + c9 x^8) on [0, 1],
  // |error| <= 1e-5 rad.
  f4 atan1, atan3, atan5, atan7, atan9;
};

template <class M>
typename M::f4 clamp(M& m, const typename M::f4& x, const typename M::f4& lo,
                     const typename M::f4& hi) {
  return m.min(m.max(x, lo), hi);
}

template <class M>
typename M::f4 absolute(M& m, const MathConstants<M>& k, const typename M::f4& x) {
  return m.asF4(m.bitAnd(m.asU4(x), k.magnitude));
}

// 1/x: estimate r0, then r1 = r0 + r0 (1 - x r0).
template <class M>
typename M::f4 reciprocal(M& m, const MathConstants<M>& k, const typename M::f4& x) {
  const auto r0 = m.re(x);
  return m.madd(r0, m.nmsub(x, r0, k.one), r0);
}

// 1/sqrt(x): estimate y0, then y1 = y0 + y0 (1/2 - (x/2) y0^2).
template <class M>
typename M::f4 reciprocalSqrt(M& m, const MathConstants<M>& k, const typename M::f4& x) {
  const auto y0 = m.rsqrte(x);
  const auto halfXy0 = m.mul(m.mul(x, k.half), y0);
  return m.madd(y0, m.nmsub(halfXy0, y0, k.half), y0);
}

// sqrt(x) for x >= 0 as x / sqrt(x), with 0 for 0.
template <class M>
typename M::f4 squareRoot(M& m, const MathConstants<M>& k, const typename M::f4& x) {
  return m.mul(x, reciprocalSqrt(m, k, m.max(x, k.tiny)));
}

// acos(y) for y in [-1, 1].
template <class M>
typename M::f4 arcCos(M& m, const MathConstants<M>& k, const typename M::f4& y) {
  const auto a = absolute(m, k, y);
  auto p = m.madd(k.acos3, a, k.acos2);
  p = m.madd(p, a, k.acos1);
  p = m.madd(p, a, k.acos0);
  const auto r = m.mul(squareRoot(m, k, m.sub(k.one, a)), p);
  return m.sel(r, m.sub(k.pi, r), m.cmpgt(k.zero, y));
}

// atan2(p, q) for p, q >= 0 (an angle in [0, pi/2]); pi/2 for p = q = 0, the limit the cap
// model needs where both vanish (A = 1, cos b = 1).
template <class M>
typename M::f4 arcTan2Positive(M& m, const MathConstants<M>& k, const typename M::f4& p,
                               const typename M::f4& q) {
  const auto pLarger = m.nor(m.cmpgt(q, p), m.cmpgt(q, p));  // p >= q
  const auto lo = m.sel(p, q, pLarger);
  const auto hi = m.sel(q, p, pLarger);
  const auto t = m.mul(lo, reciprocal(m, k, m.max(hi, k.tiny)));
  const auto t2 = m.mul(t, t);
  auto s = m.madd(k.atan9, t2, k.atan7);
  s = m.madd(s, t2, k.atan5);
  s = m.madd(s, t2, k.atan3);
  s = m.madd(s, t2, k.atan1);
  const auto a = m.mul(s, t);
  return m.sel(a, m.sub(k.halfPi, a), pLarger);
}

}  // namespace aof::spu
