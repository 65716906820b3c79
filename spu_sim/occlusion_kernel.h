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
template <class M>
typename M::f4 capOcclusionKernel(M& m, const MathConstants<M>& k, const typename M::f4& aIn,
                                  const typename M::f4& cosBIn) {
    const auto A = clamp(m, aIn, k.zero, k.one);
    const auto c = clamp(m, cosBIn, k.minusOne, k.one);
    const auto cosS = m.sub(k.one, A);
    const auto sin2S = m.mul(A, m.sub(k.two, A));
    const auto sinS = squareRoot(m, k, sin2S);
    const auto sinB = squareRoot(m, k, m.max(m.nmsub(c, c, k.one), k.zero));

    const auto full = m.mul(sin2S, c);

    const auto cosSc = m.mul(cosS, c);
    const auto y = clamp(m, m.sub(k.zero, m.mul(cosSc, reciprocal(m, k, m.max(m.mul(sinS, sinB), k.tiny)))),
                         k.minusOne, k.one);
    const auto root = squareRoot(m, k, m.max(m.nmsub(y, y, k.one), k.zero));
    const auto q = m.mul(sinB, root);
    const auto e1 = m.mul(m.mul(c, arcCos(m, k, y)), sin2S);
    const auto e2 = m.mul(m.mul(cosS, sinS), q);
    const auto e = m.add(m.sub(e1, e2), arcTan2Positive(m, k, m.mul(q, sinS), cosS));
    const auto partial = clamp(m, m.mul(e, k.invPi), k.zero, k.one);

    // As in the closed form, cos b >= sin s is the full case and cos b <= -sin s is zero.
    const auto partialSide = m.cmpgt(sinS, c);
    const auto notBelow = m.cmpgt(c, m.sub(k.zero, sinS));
    const auto o = m.sel(full, m.sel(k.zero, partial, notBelow), partialSide);
    return clamp(m, o, k.zero, k.one);
}

}  // namespace aof::spu
