// The decal pass's kernels (decal_pass.h): a receiver in decal space, the texels the
// receivers a decal covers touch, and the decal over a window of its decoded texels. Templated
// on an Unrolled machine, so that they run natively on the host and, counted, calibrate the
// cost model (kernel_costs.h).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "spu_sim/decal_table.h"
#include "spu_sim/simd_math.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

namespace decal_detail {
inline constexpr float kBelow = 0.25f;  // kDecalBelow (base/decal.h)
// Layer k of a decal lies in channel kDecalLayerChannel[k] (base/decal.h).
inline constexpr int kLayerChannel[4] = {3, 0, 1, 2};
}  // namespace decal_detail

// The decal's record in registers, shared by the copies of the unrolled loop (M is an
// Unrolled machine: one copy per group of 4 pixels of an iteration).
template <class M>
struct DecalConstants {
  using f4 = typename M::f4;
  using u4 = typename M::u4;
  using Base = typename M::Base;
  DecalConstants(M& m, std::span<const std::byte> record, bool onSelf, std::uint32_t idLead)
      : k(m) {
    Base& b = m.base();
    auto splat = [&](std::size_t offset, int lane) {
      return b.splatLane(b.loadF4(record, offset), lane);
    };
    for (int r = 0; r < 3; ++r) {
      const std::size_t row = offsetof(DecalEvalRecord, decalFromCamera) + 16 * r;
      m0[r] = M::share(splat(row, 0));
      m1[r] = splat(row, 1);
      m2[r] = splat(row, 2);
      t[r] = M::share(splat(row, 3));
      normal[r] = M::share(splat(offsetof(DecalEvalRecord, planeNormal), r));
    }
    for (int a = 0; a < 2; ++a) {
      scale[a] = M::share(splat(offsetof(DecalEvalRecord, texelScale), a));
      texMax[a] = M::share(splat(offsetof(DecalEvalRecord, texelMax), a));
    }
    static_assert(offsetof(DecalEvalRecord, blockPitch) == 112);
    const auto words = b.loadU4(record, offsetof(DecalEvalRecord, blockPitch));
    selfFirst = M::share(b.splatLane(words, 1));
    selfLast = M::share(b.splatLane(words, 2));
    receiveSelf = m.splats(onSelf ? 0xffffffffu : 0u);
    notReceiver = m.splats(kNotReceiverDepth);
    below = m.splats(-decal_detail::kBelow);
    inverseSnormMax = m.splats(1.0f / kSnorm16Max);
    fourF = m.splats(4.0f);
    three = m.splats(3.0f);
    oneBits = m.splats(std::uint32_t{0x3f800000u});
    for (std::uint32_t ch = 0; ch < 4; ++ch) {
      std::array<std::uint32_t, 4> pattern{};
      for (std::uint32_t lane = 0; lane < 4; ++lane)
        pattern[lane] =
            0x80u | (4 * lane + ch) << 8 | (16 + 4 * lane + 2) << 16 | (16 + 4 * lane + 3) << 24;
      channel[ch] = m.constU4(pattern);
    }
    classPattern = tile_detail::classPatterns(m, idLead);
    pixelOffsets = tile_detail::copyPixelOffsets(m);
  }
  MathConstants<M> k;
  typename Base::f4 m1[3], m2[3];  // per row, on one copy
  f4 m0[3], t[3], normal[3], scale[2], texMax[2];
  u4 selfFirst, selfLast, receiveSelf, oneBits, classPattern;
  u4 channel[4];  // byte ch of each texel word into bits 8..15 of the word 0x3f800000
  f4 notReceiver, below, inverseSnormMax, fourF, three, pixelOffsets;
};

// A receiver in decal space: its position q (s, t over the region, w the height over the
// plane) and whether the decal covers it (in its region, and not its own object unless decals
// fall on it); with kCorners its clamped texel coordinates g and bilinear corners too.
template <class B>
struct DecalPoint {
  typename B::f4 q[3], g[2], lower[2], upper[2], w;
  typename B::u4 live;
};

// Clamped texel coordinates of positions q and their bilinear corners: each is a
// non-decreasing function of q (the touched-texels pass relies on it).
template <class M>
void texelCorners(M& m, const DecalConstants<M>& c, const typename M::f4 q[2], typename M::f4 g[2],
                  typename M::f4 lower[2], typename M::f4 upper[2]) {
  const auto& k = c.k;
  for (int a = 0; a < 2; ++a) {
    g[a] = clamp(m, m.msub(q[a], c.scale[a], k.half), k.zero, c.texMax[a]);
    lower[a] = m.convtf(m.convts(g[a]));  // floor: g >= 0
    upper[a] = m.min(m.add(lower[a], k.one), c.texMax[a]);
  }
}

template <bool kCorners, class M>
DecalPoint<M> decalPoint(M& m, const DecalConstants<M>& c, const TileView& t, std::uint32_t row,
                         std::uint32_t iteration, const typename M::f4 rowB[3],
                         const typename M::f4& rx) {
  const auto& k = c.k;
  auto& b = m.base();
  DecalPoint<M> p;
  const auto depth = m.loadF4(t.depth, tile_detail::inputOffset(t, row, iteration), 16);
  const std::size_t idAt =
      std::size_t{row} * t.idStride + std::size_t{iteration} * kIterationClassBytes;
  std::array<typename M::Base::u4, kIterationClassBytes / 16 + 1> quadwords;
  for (std::size_t q = 0; q < quadwords.size(); ++q) quadwords[q] = b.loadU4(t.ids, idAt + 16 * q);
  typename M::u4 source;
  for (int u = 0; u < M::kCopies; ++u)
    source[u] = quadwords[tile_detail::classQuadword(t.idLead, u)];
  const auto classes = m.shuffle(source, source, c.classPattern);
  const auto receiver = m.cmpgt(c.notReceiver, depth);
  const auto d = m.sel(k.zero, depth, receiver);
  auto& q = p.q;
  for (int i = 0; i < 3; ++i) q[i] = m.madd(d, m.madd(c.m0[i], rx, rowB[i]), c.t[i]);
  auto outside = m.bitOr(m.cmpgt(k.zero, q[0]), m.cmpgt(q[0], k.one));
  outside = m.bitOr(outside, m.bitOr(m.cmpgt(k.zero, q[1]), m.cmpgt(q[1], k.one)));
  outside = m.bitOr(outside, m.bitOr(m.cmpgt(c.below, q[2]), m.cmpgt(q[2], k.one)));
  const auto self = m.nor(m.cmpgt(c.selfFirst, classes), m.cmpgt(classes, c.selfLast));
  const auto excluded = m.andc(self, c.receiveSelf);
  p.live = m.andc(m.andc(receiver, outside), excluded);
  if constexpr (kCorners) texelCorners(m, c, q, p.g, p.lower, p.upper);
  p.w = q[2];
  return p;
}

// The row's part of the decal-space position, made once on one copy and shared.
template <class M>
void rowSetUp(M& m, const DecalConstants<M>& c, const TileView& t, std::uint32_t row,
              typename M::f4 rowB[3]) {
  auto& b = m.base();
  const auto ry = b.splats((t.y0 + static_cast<float>(row)) * t.rayScaleY + t.rayBiasY);
  for (int i = 0; i < 3; ++i) rowB[i] = M::share(b.msub(c.m1[i], ry, c.m2[i]));
  b.scalarOp(Pipe::Even, 2);
  b.branch(true);
}

namespace decal_detail {

// Lane-wise min or max over the copies and lanes of v.
template <class M>
float reduce(M& m, const typename M::f4& v, bool wantMax) {
  auto& b = m.base();
  auto r = v[0];
  for (int u = 1; u < M::kCopies; ++u) r = wantMax ? b.max(r, v[u]) : b.min(r, v[u]);
  for (auto pattern : {wordShufflePattern(2, 3, 0, 1), wordShufflePattern(1, 0, 3, 2)}) {
    const auto s = b.shuffle(r, r, b.constU4(pattern));
    r = wantMax ? b.max(r, s) : b.min(r, s);
  }
  return b.extract(r, 0);
}

}  // namespace decal_detail

struct TexelWindow {
  bool any = false;
  std::uint32_t x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // texels, inclusive
  std::vector<PassRange> blocks;  // of the ranges, the blocks with a receiver the decal covers
};

// The texels the receivers the decal covers reach (both bilinear corners), and which of the
// culling blocks in `ranges` hold such a receiver (the evaluate pass runs over those only).
template <class M>
TexelWindow touchedTexels(M& m, const DecalConstants<M>& c, const TileView& t,
                          std::span<const PassRange> ranges) {
  auto& b = m.base();
  TexelWindow w;
  std::vector<typename M::u4> blockLive;  // per iteration of the run: any lane covered
  const auto big = m.splats(1e9f), none = m.splats(-1.0f);
  typename M::f4 lo[2] = {big, big}, hi[2] = {none, none};
  const auto rayScaleX = m.splats(t.rayScaleX), rayBiasX = m.splats(t.rayBiasX),
             step = m.splats(static_cast<float>(kIterationPixels));
  const auto noLane = m.splats(0u);
  for (const PassRange& range : ranges) {
    blockLive.assign(range.iterations(), noLane);
    for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
      typename M::f4 rowB[3];
      rowSetUp(m, c, t, r, rowB);
      auto px = m.add(m.splats(t.x0 + static_cast<float>(range.iterationBegin * kIterationPixels)),
                      c.pixelOffsets);
      for (std::uint32_t i = range.iterationBegin; i < range.iterationEnd; ++i) {
        const auto rx = m.madd(px, rayScaleX, rayBiasX);
        px = m.add(px, step);
        const DecalPoint<M> p = decalPoint<false>(m, c, t, r, i, rowB, rx);
        for (int a = 0; a < 2; ++a) {
          lo[a] = m.min(lo[a], m.sel(big, p.q[a], p.live));
          hi[a] = m.max(hi[a], m.sel(none, p.q[a], p.live));
        }
        auto& live = blockLive[i - range.iterationBegin];
        live = m.bitOr(live, p.live);
        tile_detail::iterationOverhead(m);
      }
    }
    // The run's blocks: keep those with a covered receiver, in runs again.
    for (std::uint32_t i = range.iterationBegin; i < range.iterationEnd; ++i) {
      const auto& live = blockLive[i - range.iterationBegin];
      auto any = live[0];
      for (int u = 1; u < M::kCopies; ++u) any = b.bitOr(any, live[u]);
      for (auto pattern : {wordShufflePattern(2, 3, 0, 1), wordShufflePattern(1, 0, 3, 2)})
        any = b.bitOr(any, b.shuffle(any, any, b.constU4(pattern)));
      const bool covered = b.extract(any, 0) != 0;
      b.branch(false, !covered);
      if (!covered) continue;
      if (!w.blocks.empty() && w.blocks.back().rowBegin == range.rowBegin &&
          w.blocks.back().iterationEnd == i)
        ++w.blocks.back().iterationEnd;
      else
        w.blocks.push_back({range.rowBegin, range.rowEnd, i, i + 1});
    }
  }
  // A covered receiver has s in [0, 1]: the largest is below 0 when none is.
  const bool covered = decal_detail::reduce(m, hi[0], true) >= 0;
  m.branch(false, !covered);
  if (!covered) return w;
  w.any = true;
  // The corners of the extreme positions bound those of every covered receiver (texelCorners
  // is monotonic). A lane that saw none holds a sentinel whose corners do not widen the bounds:
  // big gives texMax, -1 gives corner 0 and 1 (no more than a covered receiver's upper corner).
  typename M::f4 g[2], lower[2], upper[2], ignored[2];
  texelCorners(m, c, lo, g, lower, ignored);
  texelCorners(m, c, hi, g, ignored, upper);
  w.x0 = static_cast<std::uint32_t>(decal_detail::reduce(m, lower[0], false));
  w.y0 = static_cast<std::uint32_t>(decal_detail::reduce(m, lower[1], false));
  w.x1 = static_cast<std::uint32_t>(decal_detail::reduce(m, upper[0], true));
  w.y1 = static_cast<std::uint32_t>(decal_detail::reduce(m, upper[1], true));
  return w;
}

// A window of a decal's texels in the local store: texels [x0, x1] x [y0, y1] (whole blocks),
// owning the receivers whose lower bilinear corner lies in [ownX0, ownX1] x [ownY0, ownY1]
// (their upper corner is then in the window too).
struct DecalWindow {
  std::uint32_t x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  std::uint32_t ownX0 = 0, ownX1 = 0, ownY0 = 0, ownY1 = 0;
  std::uint32_t width() const { return x1 - x0 + 1; }
  std::uint32_t height() const { return y1 - y0 + 1; }
  std::uint32_t blocksX() const { return width() / 4; }
  std::uint32_t blocksY() const { return height() / 4; }
};

// The decal over a window of its decoded texels (texel (x, y) at ((y - y0) * width + x - x0) * 4
// of `texels`) multiplied into the AO product: acc *= 1 - occlusion.
template <class M>
void evaluateDecal(M& m, const DecalConstants<M>& c, const TileView& t,
                   std::span<const PassRange> ranges, std::span<const std::byte> texels,
                   const DecalWindow& win) {
  const std::uint32_t ox = win.x0, oy = win.y0, width = win.width(), height = win.height();
  const auto ownX0 = m.splats(static_cast<float>(win.ownX0)),
             ownX1 = m.splats(static_cast<float>(win.ownX1));
  const auto ownY0 = m.splats(static_cast<float>(win.ownY0)),
             ownY1 = m.splats(static_cast<float>(win.ownY1));
  const auto& k = c.k;
  const auto rayScaleX = m.splats(t.rayScaleX), rayBiasX = m.splats(t.rayBiasX),
             step = m.splats(static_cast<float>(kIterationPixels));
  const auto wx0 = m.splats(static_cast<float>(ox)),
             wx1 = m.splats(static_cast<float>(ox + width - 1));
  const auto wy0 = m.splats(static_cast<float>(oy)),
             wy1 = m.splats(static_cast<float>(oy + height - 1));
  const auto rowBytes = m.splats(4.0f * width);
  const auto originBias = m.splats(-(4.0f * width * oy + 4.0f * ox));
  const auto inverse255 = m.splats(1.0f / 255.0f * 32768.0f);  // of the byte units times 2^-15
  for (const PassRange& range : ranges)
    for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
      typename M::f4 rowB[3];
      rowSetUp(m, c, t, r, rowB);
      auto px = m.add(m.splats(t.x0 + static_cast<float>(range.iterationBegin * kIterationPixels)),
                      c.pixelOffsets);
      for (std::uint32_t i = range.iterationBegin; i < range.iterationEnd; ++i) {
        const auto rx = m.madd(px, rayScaleX, rayBiasX);
        px = m.add(px, step);
        const DecalPoint<M> p = decalPoint<true>(m, c, t, r, i, rowB, rx);
        // A lane belongs to the window that owns its lower bilinear corner.
        const auto owned = m.nor(m.bitOr(m.cmpgt(ownX0, p.lower[0]), m.cmpgt(p.lower[0], ownX1)),
                                 m.bitOr(m.cmpgt(ownY0, p.lower[1]), m.cmpgt(p.lower[1], ownY1)));
        const auto live = m.bitAnd(p.live, owned);
        // Lanes the decal does not cover are clamped into the window: their loads stay in it.
        const auto x0 = clamp(m, p.lower[0], wx0, wx1), x1 = clamp(m, p.upper[0], wx0, wx1);
        const auto y0 = clamp(m, p.lower[1], wy0, wy1), y1 = clamp(m, p.upper[1], wy0, wy1);
        const auto fx = m.sub(p.g[0], p.lower[0]), fy = m.sub(p.g[1], p.lower[1]);
        const auto row0 = m.madd(y0, rowBytes, originBias), row1 = m.madd(y1, rowBytes, originBias);
        const auto col0 = m.mul(x0, c.fourF), col1 = m.mul(x1, c.fourF);
        const std::array<typename M::u4, 4> offsets = {
            m.asU4(m.convts(m.add(row0, col0))), m.asU4(m.convts(m.add(row0, col1))),
            m.asU4(m.convts(m.add(row1, col0))), m.asU4(m.convts(m.add(row1, col1)))};
        std::array<typename M::u4, 4> texel;
        for (int n = 0; n < 4; ++n) texel[n] = m.gather4(texels, offsets[n]);
        // Bilinear per layer, in byte units scaled by 2^-15: a texel byte v becomes the float
        // 1 + v / 2^15 by one shuffle (odd pipe), and l - 1 = v / 2^15 and the differences are
        // exact, so every value below has the bits of the byte-unit value times 2^-15 (as in
        // evaluateFieldPass). Software-pipelined over the layers: layer l's shuffles issue
        // alternating with layer l-1's subtractions and lerps (even pipe), so they dual-issue.
        typename M::f4 layer[4], corner[2][4], d01, a0, d23, a2, top, bottom, rise;
        auto& b = m.base();
        for (int l = 0; l <= 4; ++l)
          for (int e = 0; e < 8; ++e) {
            const bool even = l > 0, odd = l < 4 && e < 4;
            if (!even && !odd) break;
            m.interleave(
                [&](int u) {
                  if (!even) return;
                  const auto* v = corner[(l - 1) % 2];
                  switch (e) {
                    case 0:
                      d01[u] = b.sub(v[1][u], v[0][u]);
                      break;
                    case 1:
                      a0[u] = b.sub(v[0][u], k.one[u]);
                      break;
                    case 2:
                      d23[u] = b.sub(v[3][u], v[2][u]);
                      break;
                    case 3:
                      a2[u] = b.sub(v[2][u], k.one[u]);
                      break;
                    case 4:
                      top[u] = b.madd(fx[u], d01[u], a0[u]);
                      break;
                    case 5:
                      bottom[u] = b.madd(fx[u], d23[u], a2[u]);
                      break;
                    case 6:
                      rise[u] = b.sub(bottom[u], top[u]);
                      break;
                    default:
                      layer[l - 1][u] = b.madd(fy[u], rise[u], top[u]);
                  }
                },
                [&](int u) {
                  if (!odd) return;
                  const int ch = decal_detail::kLayerChannel[l];
                  corner[l % 2][e][u] =
                      b.asF4(b.shuffle(texel[e][u], c.oneBits[u], c.channel[ch][u]));
                });
          }
        // layerOcclusion: linear between the layers at w = k / 4 and 0 at w = 1; below the
        // plane the plane layer fades to 0 over kDecalBelow.
        const auto x = m.mul(p.w, c.fourF);
        const auto kf = m.min(m.convtf(m.convts(m.max(x, k.zero))), c.three);
        const auto f = m.sub(x, kf);
        const auto k1 = m.cmpgt(kf, k.half), k2 = m.cmpgt(kf, m.splats(1.5f)),
                   k3 = m.cmpgt(kf, m.splats(2.5f));
        const auto lower = m.sel(m.sel(m.sel(layer[0], layer[1], k1), layer[2], k2), layer[3], k3);
        const auto upper = m.sel(m.sel(m.sel(layer[1], layer[2], k1), layer[3], k2), k.zero, k3);
        const auto above = m.madd(f, m.sub(upper, lower), lower);
        const auto under = m.mul(layer[0], m.madd(p.w, c.fourF, k.one));
        const auto occlusionBytes = m.sel(above, under, m.cmpgt(k.zero, p.w));
        // The receiver's normal (decodeOctahedral, normal_packing.h) against the plane's.
        const auto packed = m.asI4(m.loadU4(t.normal, tile_detail::inputOffset(t, r, i), 16));
        auto nx = m.mul(m.convtf(m.sr(m.sl(packed, 16), 16)), c.inverseSnormMax);
        auto ny = m.mul(m.convtf(m.sr(packed, 16)), c.inverseSnormMax);
        const auto nz = m.sub(m.sub(k.one, absolute(m, k, nx)), absolute(m, k, ny));
        const auto fold = m.max(m.sub(k.zero, nz), k.zero);
        nx = m.sub(nx, m.asF4(m.bitOr(m.asU4(fold), m.bitAnd(m.asU4(nx), k.sign))));
        ny = m.sub(ny, m.asF4(m.bitOr(m.asU4(fold), m.bitAnd(m.asU4(ny), k.sign))));
        const auto length2 = m.madd(nx, nx, m.madd(ny, ny, m.mul(nz, nz)));
        const auto dot = m.madd(nx, c.normal[0], m.madd(ny, c.normal[1], m.mul(nz, c.normal[2])));
        const auto cosine =
            clamp(m, m.mul(dot, reciprocalSqrt(m, k, m.max(length2, k.tiny))), k.minusOne, k.one);
        const auto facing = m.madd(cosine, k.half, k.half);
        const auto o = clamp(m, m.mul(m.mul(occlusionBytes, inverse255), facing), k.zero, k.one);
        const std::size_t accAt = tile_detail::accOffset(t, r, i);
        const auto acc = m.loadF4(t.acc, accAt, 16);
        m.store(t.acc, accAt, 16, m.nmsub(acc, m.sel(k.zero, o, live), acc));
        tile_detail::iterationOverhead(m);
      }
    }
}

}  // namespace aof::spu
