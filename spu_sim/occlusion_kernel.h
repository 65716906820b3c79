// The occlusion models of base/occlusion.h as branch-free SIMD kernels: both cases of the
// exact cap are computed for every lane and the right one is selected. acos and atan are
// polynomials (simd_math.h); engine_tests/occlusion_kernel_enginetest.cpp measures the
// error over the whole (A, cos b) square against the double-precision closed form.
#pragma once

#include "spu_sim/simd_math.h"

namespace aof::spu {

template <class M>
typename M::f4 coneOcclusionKernel(M& m, const MathConstants<M>& k, const typename M::f4& A,
                                   const typename M::f4& cosB) {
  return m.mul(clamp(m, A, k.zero, k.one), clamp(m, cosB, k.zero, k.one));
}

// Cap of half-angle s (cos s = 1 - A) at angle b from the normal; see base/occlusion.h.
// The partial case is rewritten with x = cot s folded into its factors so that nothing is
// divided by sin s alone:
//   x sin^2 s = cos s sin s,   y = -cos s cos b / (sin s sin b),
//   atan(sin b sqrt(1 - y^2) / x) = atan2(sin s sin b sqrt(1 - y^2), cos s).
//
// The steps are those of squareRoot, reciprocal, arcCos and arcTan2Positive (simd_math.h),
// issued so that independent chains alternate (sin s with sin b; acos with the root and the
// atan), as a list scheduler orders a basic block: a float op's result is not used by the
// next op, which hides the 6-cycle latency. capOcclusionKernelPlain is the same arithmetic
// written one function after the other; the two give the same bits (tested).
template <class M>
typename M::f4 capOcclusionKernel(M& m, const MathConstants<M>& k, const typename M::f4& aIn,
                                  const typename M::f4& cosBIn) {
  const auto A = clamp(m, aIn, k.zero, k.one);
  const auto c = clamp(m, cosBIn, k.minusOne, k.one);
  const auto twoMinusA = m.sub(k.two, A);
  const auto oneMinusC2 = m.nmsub(c, c, k.one);
  const auto cosS = m.sub(k.one, A);
  const auto sin2S = m.mul(A, twoMinusA);
  const auto sinB2 = m.max(oneMinusC2, k.zero);
  // sinS = squareRoot(sin2S) and sinB = squareRoot(sinB2), in lockstep.
  const auto xs = m.max(sin2S, k.tiny);
  const auto xb = m.max(sinB2, k.tiny);
  const auto ys = m.rsqrte(xs);
  const auto yb = m.rsqrte(xb);
  const auto hs = m.mul(xs, k.half);
  const auto hb = m.mul(xb, k.half);
  const auto cosSc = m.mul(cosS, c);
  const auto full = m.mul(sin2S, c);
  const auto hys = m.mul(hs, ys);
  const auto hyb = m.mul(hb, yb);
  const auto es = m.nmsub(hys, ys, k.half);
  const auto eb = m.nmsub(hyb, yb, k.half);
  const auto rs = m.madd(ys, es, ys);
  const auto rb = m.madd(yb, eb, yb);
  const auto sinS = m.mul(sin2S, rs);
  const auto sinB = m.mul(sinB2, rb);
  // y = -cos s cos b / max(sin s sin b, tiny), clamped.
  const auto denominator = m.max(m.mul(sinS, sinB), k.tiny);
  const auto minusSinS = m.sub(k.zero, sinS);
  const auto cosSsinS = m.mul(cosS, sinS);
  const auto r0 = m.re(denominator);
  const auto partialSide = m.cmpgt(sinS, c);
  const auto notBelow = m.cmpgt(c, minusSinS);
  const auto r1 = m.madd(r0, m.nmsub(denominator, r0, k.one), r0);
  const auto y = clamp(m, m.sub(k.zero, m.mul(cosSc, r1)), k.minusOne, k.one);
  // acos(y) (chain a) and root = squareRoot(max(1 - y^2, 0)) (chain r), in lockstep.
  const auto ay = absolute(m, k, y);
  const auto oneMinusY2 = m.nmsub(y, y, k.one);
  const auto oneMinusAy = m.sub(k.one, ay);
  auto poly = m.madd(k.acos3, ay, k.acos2);
  const auto w = m.max(oneMinusY2, k.zero);
  const auto xa = m.max(oneMinusAy, k.tiny);
  const auto xr = m.max(w, k.tiny);
  const auto ya = m.rsqrte(xa);
  const auto yr = m.rsqrte(xr);
  const auto ha = m.mul(xa, k.half);
  const auto hr = m.mul(xr, k.half);
  poly = m.madd(poly, ay, k.acos1);
  const auto hya = m.mul(ha, ya);
  const auto hyr = m.mul(hr, yr);
  const auto ea = m.nmsub(hya, ya, k.half);
  const auto er = m.nmsub(hyr, yr, k.half);
  poly = m.madd(poly, ay, k.acos0);
  const auto ra = m.madd(ya, ea, ya);
  const auto rr = m.madd(yr, er, yr);
  const auto sqrtA = m.mul(oneMinusAy, ra);
  const auto root = m.mul(w, rr);
  const auto acosMagnitude = m.mul(sqrtA, poly);
  const auto q = m.mul(sinB, root);
  const auto acosY = m.sel(acosMagnitude, m.sub(k.pi, acosMagnitude), m.cmpgt(k.zero, y));
  // atan2(q sin s, cos s), both >= 0.
  const auto P = m.mul(q, sinS);
  const auto e2 = m.mul(cosSsinS, q);
  const auto e1 = m.mul(m.mul(c, acosY), sin2S);
  const auto qLarger = m.cmpgt(cosS, P);
  const auto pLarger = m.nor(qLarger, qLarger);  // P >= cos s
  const auto lo = m.sel(P, cosS, pLarger);
  const auto hi = m.sel(cosS, P, pLarger);
  const auto hiFloor = m.max(hi, k.tiny);
  const auto e12 = m.sub(e1, e2);
  const auto t0 = m.re(hiFloor);
  const auto t1 = m.madd(t0, m.nmsub(hiFloor, t0, k.one), t0);
  const auto t = m.mul(lo, t1);
  const auto t2 = m.mul(t, t);
  auto series = m.madd(k.atan9, t2, k.atan7);
  series = m.madd(series, t2, k.atan5);
  series = m.madd(series, t2, k.atan3);
  series = m.madd(series, t2, k.atan1);
  const auto angle = m.mul(series, t);
  const auto atan = m.sel(angle, m.sub(k.halfPi, angle), pLarger);
  const auto e = m.add(e12, atan);
  const auto partial = clamp(m, m.mul(e, k.invPi), k.zero, k.one);

  // As in the closed form, cos b >= sin s is the full case and cos b <= -sin s is zero.
  const auto o = m.sel(full, m.sel(k.zero, partial, notBelow), partialSide);
  return clamp(m, o, k.zero, k.one);
}

// The same arithmetic as capOcclusionKernel, one function after the other (the statement the
// scheduled version is tested against).
template <class M>
typename M::f4 capOcclusionKernelPlain(M& m, const MathConstants<M>& k, const typename M::f4& aIn,
                                       const typename M::f4& cosBIn) {
  const auto A = clamp(m, aIn, k.zero, k.one);
  const auto c = clamp(m, cosBIn, k.minusOne, k.one);
  const auto cosS = m.sub(k.one, A);
  const auto sin2S = m.mul(A, m.sub(k.two, A));
  const auto sinS = squareRoot(m, k, sin2S);
  const auto sinB = squareRoot(m, k, m.max(m.nmsub(c, c, k.one), k.zero));

  const auto full = m.mul(sin2S, c);

  const auto cosSc = m.mul(cosS, c);
  const auto y =
      clamp(m, m.sub(k.zero, m.mul(cosSc, reciprocal(m, k, m.max(m.mul(sinS, sinB), k.tiny)))),
            k.minusOne, k.one);
  const auto root = squareRoot(m, k, m.max(m.nmsub(y, y, k.one), k.zero));
  const auto q = m.mul(sinB, root);
  const auto e1 = m.mul(m.mul(c, arcCos(m, k, y)), sin2S);
  const auto e2 = m.mul(m.mul(cosS, sinS), q);
  const auto e = m.add(m.sub(e1, e2), arcTan2Positive(m, k, m.mul(q, sinS), cosS));
  const auto partial = clamp(m, m.mul(e, k.invPi), k.zero, k.one);

  const auto partialSide = m.cmpgt(sinS, c);
  const auto notBelow = m.cmpgt(c, m.sub(k.zero, sinS));
  const auto o = m.sel(full, m.sel(k.zero, partial, notBelow), partialSide);
  return clamp(m, o, k.zero, k.one);
}

}  // namespace aof::spu
