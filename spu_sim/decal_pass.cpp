#include "spu_sim/decal_pass.h"

#include <algorithm>
#include <array>
#include <optional>
#include <sstream>

#include "spu_sim/compute_segment.h"
#include "spu_sim/decal_table.h"
#include "spu_sim/dxt5_decode.h"
#include "spu_sim/simd_math.h"

namespace aof::spu {
namespace {

constexpr std::uint32_t kTagDecalInputs = 8;  // cull table, records
constexpr std::uint32_t kTagDecalBlocks = 9;
constexpr float kBelow = 0.25f;  // kDecalBelow (base/decal.h)
// Layer k of a decal lies in channel kDecalLayerChannel[k] (base/decal.h).
constexpr int kLayerChannel[4] = {3, 0, 1, 2};

std::uint32_t ceilDiv(std::uint32_t v, std::uint32_t d) {
  return (v + d - 1) / d;
}
Ea highWord(Ea ea) {
  return ea & 0xFFFF'FFFF'0000'0000ull;
}
std::uint32_t lowWord(Ea ea) {
  return static_cast<std::uint32_t>(ea);
}

std::span<const DmaListElement> placeList(LocalStore& ls, const LsBuffer& buffer,
                                          const std::vector<DmaListElement>& list) {
  const std::span<DmaListElement> all = ls.span<DmaListElement>(buffer);
  std::copy(list.begin(), list.end(), all.begin());
  return all.first(list.size());
}

void appendChunks(std::vector<DmaListElement>& out, Ea ea, std::uint32_t bytes) {
  for (std::uint32_t done = 0; done < bytes;) {
    const std::uint32_t size = std::min(bytes - done, kMaxDmaTransferBytes);
    out.push_back({size, lowWord(ea + done)});
    done += size;
  }
}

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
    below = m.splats(-kBelow);
    inverseSnormMax = m.splats(1.0f / kSnorm16Max);
    fourF = m.splats(4.0f);
    three = m.splats(3.0f);
    low8 = m.splats(0xffu);
    classPattern = tile_detail::classPatterns(m, idLead);
    pixelOffsets = tile_detail::copyPixelOffsets(m);
  }
  MathConstants<M> k;
  typename Base::f4 m1[3], m2[3];  // per row, on one copy
  f4 m0[3], t[3], normal[3], scale[2], texMax[2];
  u4 selfFirst, selfLast, receiveSelf, low8, classPattern;
  f4 notReceiver, below, inverseSnormMax, fourF, three, pixelOffsets;
};

// A receiver in decal space: clamped texel coordinates, the height w, and whether the decal
// covers it (in its region, and not its own object unless decals fall on it).
template <class B>
struct DecalPoint {
  typename B::f4 g[2], lower[2], upper[2], w;
  typename B::u4 live;
};

template <class M>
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
  typename M::f4 q[3];
  for (int i = 0; i < 3; ++i) q[i] = m.madd(d, m.madd(c.m0[i], rx, rowB[i]), c.t[i]);
  auto outside = m.bitOr(m.cmpgt(k.zero, q[0]), m.cmpgt(q[0], k.one));
  outside = m.bitOr(outside, m.bitOr(m.cmpgt(k.zero, q[1]), m.cmpgt(q[1], k.one)));
  outside = m.bitOr(outside, m.bitOr(m.cmpgt(c.below, q[2]), m.cmpgt(q[2], k.one)));
  const auto self = m.nor(m.cmpgt(c.selfFirst, classes), m.cmpgt(classes, c.selfLast));
  const auto excluded = m.andc(self, c.receiveSelf);
  p.live = m.andc(m.andc(receiver, outside), excluded);
  for (int a = 0; a < 2; ++a) {
    p.g[a] = clamp(m, m.msub(q[a], c.scale[a], k.half), k.zero, c.texMax[a]);
    p.lower[a] = m.convtf(m.convts(p.g[a]));  // floor: g >= 0
    p.upper[a] = m.min(m.add(p.lower[a], k.one), c.texMax[a]);
  }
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
        const DecalPoint<M> p = decalPoint(m, c, t, r, i, rowB, rx);
        for (int a = 0; a < 2; ++a) {
          lo[a] = m.min(lo[a], m.sel(big, p.lower[a], p.live));
          hi[a] = m.max(hi[a], m.sel(none, p.upper[a], p.live));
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
  const float x1 = reduce(m, hi[0], true);
  m.branch(false, x1 < 0);
  if (x1 < 0) return w;
  w.any = true;
  w.x0 = static_cast<std::uint32_t>(reduce(m, lo[0], false));
  w.y0 = static_cast<std::uint32_t>(reduce(m, lo[1], false));
  w.x1 = static_cast<std::uint32_t>(x1);
  w.y1 = static_cast<std::uint32_t>(reduce(m, hi[1], true));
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

// Windows over the touched texels, each of at most `budget` bytes of blocks, decoded texels
// and list: the whole when it fits, else bands of block rows, else of block rows and columns.
std::vector<DecalWindow> planDecalWindows(const TexelWindow& touched, std::uint32_t budget,
                                          const std::string& name) {
  const std::uint32_t bx0 = touched.x0 / 4, bx1 = touched.x1 / 4, by0 = touched.y0 / 4,
                      by1 = touched.y1 / 4;
  const std::uint32_t nx = bx1 - bx0 + 1, ny = by1 - by0 + 1;
  auto bytes = [](std::uint32_t wx, std::uint32_t wy) {
    return wx * wy * (kDxt5BlockBytes + 16 * kDxt5TexelBytes) +
           wy * static_cast<std::uint32_t>(sizeof(DmaListElement)) + 256;
  };
  // Own kx by ky blocks; a window needs one more block row and column unless it is the whole.
  auto need = [&](std::uint32_t kx, std::uint32_t ky) {
    return bytes(std::min(kx + (kx < nx), nx), std::min(ky + (ky < ny), ny));
  };
  std::uint32_t kx = nx, ky = ny;
  while (ky > 1 && need(kx, ky) > budget) --ky;
  while (kx > 1 && need(kx, ky) > budget) --kx;
  if (need(kx, ky) > budget) {
    std::ostringstream message;
    message << "local store overflow: " << name << " needs " << need(kx, ky)
            << " bytes for a window of " << std::min(kx + 1, nx) << "x" << std::min(ky + 1, ny)
            << " DXT5 blocks and their texels, and only " << budget << " bytes are free";
    throw LocalStoreOverflow(message.str());
  }
  std::vector<DecalWindow> out;
  for (std::uint32_t cy = by0; cy <= by1; cy += ky)
    for (std::uint32_t cx = bx0; cx <= bx1; cx += kx) {
      DecalWindow w;
      const std::uint32_t ownBx1 = std::min(cx + kx - 1, bx1), ownBy1 = std::min(cy + ky - 1, by1);
      w.ownX0 = 4 * cx;
      w.ownX1 = 4 * ownBx1 + 3;
      w.ownY0 = 4 * cy;
      w.ownY1 = 4 * ownBy1 + 3;
      w.x0 = 4 * cx;
      w.x1 = 4 * std::min(ownBx1 + 1, bx1) + 3;
      w.y0 = 4 * cy;
      w.y1 = 4 * std::min(ownBy1 + 1, by1) + 3;
      out.push_back(w);
    }
  return out;
}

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
  const auto inverse255 = m.splats(1.0f / 255.0f);
  for (const PassRange& range : ranges)
    for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
      typename M::f4 rowB[3];
      rowSetUp(m, c, t, r, rowB);
      auto px = m.add(m.splats(t.x0 + static_cast<float>(range.iterationBegin * kIterationPixels)),
                      c.pixelOffsets);
      for (std::uint32_t i = range.iterationBegin; i < range.iterationEnd; ++i) {
        const auto rx = m.madd(px, rayScaleX, rayBiasX);
        px = m.add(px, step);
        const DecalPoint<M> p = decalPoint(m, c, t, r, i, rowB, rx);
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
        // Bilinear per layer, in byte units.
        typename M::f4 layer[4];
        for (int l = 0; l < 4; ++l) {
          const unsigned shift = 8 * kLayerChannel[l];
          typename M::f4 v[4];
          for (int n = 0; n < 4; ++n) v[n] = m.convtf(m.bitAnd(m.sr(texel[n], shift), c.low8));
          const auto top = m.madd(fx, m.sub(v[1], v[0]), v[0]);
          const auto bottom = m.madd(fx, m.sub(v[3], v[2]), v[2]);
          layer[l] = m.madd(fy, m.sub(bottom, top), top);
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

// The survivors culled again per block (kBlockRows rows by one iteration) against the block's
// frustum and depth bounds, as the fields are (tile_job.cpp, "per-block culling"): a decal's
// kernels run only over the blocks that may reach its region; one none reaches is dropped.
// The block bounds are scratch of the caller's.
template <class S>
void cullPerBlock(CountingMachine& b, Unrolled<CountingMachine, kUnroll>& m, Mfc& mfc,
                  const DecalTile& tile, const TileView& view,
                  std::span<const std::byte> tableBytes, std::vector<S>& survivors) {
  LocalStore& ls = mfc.localStore();
  PassRange all = survivors[0].range;
  for (const S& s : survivors) {
    all.rowBegin = std::min(all.rowBegin, s.range.rowBegin);
    all.rowEnd = std::max(all.rowEnd, s.range.rowEnd);
    all.iterationBegin = std::min(all.iterationBegin, s.range.iterationBegin);
    all.iterationEnd = std::max(all.iterationEnd, s.range.iterationEnd);
  }
  const std::uint32_t br0 = all.rowBegin / kBlockRows, br1 = ceilDiv(all.rowEnd, kBlockRows);
  const LsBuffer blockBounds = ls.allocate(
      "decal block depth bounds", ceilDiv(tile.height, kBlockRows) * view.iterations * 16, 16);
  computeSegment(b, mfc, "decal block depth bounds", [&] {
    blockBoundsPass(m, view, ls.span<std::byte>(blockBounds), br0, br1, all.iterationBegin,
                    all.iterationEnd);
  });
  const std::span<const float> boundsFloats = ls.span<const float>(blockBounds);
  const std::span<const std::byte> boundsBytes = ls.span<const std::byte>(blockBounds);
  auto rowsOf = [&](std::uint32_t br) {
    return std::min(tile.height, (br + 1) * kBlockRows) - br * kBlockRows;
  };
  computeSegment(b, mfc, "cull " + std::to_string(survivors.size()) + " decals per block", [&] {
    for (S& s : survivors)
      for (std::uint32_t br = s.range.rowBegin / kBlockRows; br * kBlockRows < s.range.rowEnd;
           ++br) {
        const std::uint32_t rowBegin = std::max(s.range.rowBegin, br * kBlockRows);
        const std::uint32_t rowEnd = std::min(s.range.rowEnd, (br + 1) * kBlockRows);
        for (std::uint32_t i = s.range.iterationBegin; i < s.range.iterationEnd; ++i) {
          const std::size_t at = 4 * (std::size_t{br} * view.iterations + i);
          for (int op = 0; op < 4; ++op) b.scalarOp(Pipe::Even, 2);
          const bool empty = !(boundsFloats[at] < kNotReceiverDepth);
          b.branch(false, empty);
          if (empty) continue;
          BlockFrustumInputs in;
          in.bounds = boundsBytes.subspan(4 * at, 16);
          in.x0 = static_cast<float>(tile.x0 + i * kIterationPixels);
          in.x1 =
              static_cast<float>(tile.x0 + std::min(tile.width, (i + 1) * kIterationPixels) - 1);
          in.y0 = static_cast<float>(tile.y0 + br * kBlockRows);
          in.y1 = static_cast<float>(tile.y0 + br * kBlockRows + rowsOf(br) - 1);
          in.rayScaleX = view.rayScaleX;
          in.rayBiasX = view.rayBiasX;
          in.rayScaleY = view.rayScaleY;
          in.rayBiasY = view.rayBiasY;
          const TileFrustum f = blockFrustum(b, in);
          if (fieldMissesTile(
                  m, tableBytes.subspan(s.entry * sizeof(FieldCullRecord), sizeof(FieldCullRecord)),
                  f))
            continue;
          if (!s.blocks.empty() && s.blocks.back().rowBegin == rowBegin &&
              s.blocks.back().iterationEnd == i)
            ++s.blocks.back().iterationEnd;
          else
            s.blocks.push_back({rowBegin, rowEnd, i, i + 1});
        }
      }
  });
  std::erase_if(survivors, [](const S& s) { return s.blocks.empty(); });
}

}  // namespace

DecalPassSummary runDecalPass(Mfc& mfc, const FrameLayout& frame, const DecalTile& tile,
                              TileView& view, const std::function<void()>& fetchNormals) {
  DecalPassSummary summary;
  const DecalLayout& decals = frame.decals;
  if (decals.count == 0 || !tile.bounds.any || !decals.reaches(tile.job)) return summary;
  LocalStore& ls = mfc.localStore();
  CountingMachine b;
  Unrolled<CountingMachine, kUnroll> unrolled(b);  // the fields' cull kernel's machine

  // ---- the decal cull table, then the rectangle and frustum tests --------------------------
  const std::uint32_t cullBytes =
      decals.count * static_cast<std::uint32_t>(sizeof(FieldCullRecord));
  // Everything the pass allocates is scratch, freed at its end (the normals and classes it
  // may fetch for the fields too excepted).
  std::uint32_t start = ls.used();
  const LsBuffer cullTable = ls.allocate("decal cull table", cullBytes, 128);
  const std::uint32_t listElements = ceilDiv(cullBytes, kMaxDmaTransferBytes);
  const LsBuffer lists = ls.allocate("decal DMA lists", listElements * sizeof(DmaListElement), 16);
  {
    std::vector<DmaListElement> list;
    appendChunks(list, decals.cullTableEa, cullBytes);
    mfc.getl(cullTable, 0, highWord(decals.cullTableEa), placeList(ls, lists, list),
             kTagDecalInputs, "decal cull table");
    mfc.waitTags(1u << kTagDecalInputs);
  }
  const std::span<const FieldCullRecord> table = ls.span<const FieldCullRecord>(cullTable);
  const std::span<const std::byte> tableBytes = ls.span<const std::byte>(cullTable);
  struct Survivor {
    std::uint32_t entry;
    PassRange range;
    std::vector<PassRange> blocks;  // the culling blocks of range it may reach, in runs
  };
  std::vector<Survivor> survivors;
  summary.decalsTested = decals.count;
  computeSegment(b, mfc, "cull " + std::to_string(decals.count) + " decals", [&] {
    for (std::uint32_t e = 0; e < decals.count; ++e) {
      const PassRange range = passRange(table[e], tile);
      for (int op = 0; op < 4; ++op) b.scalarOp(Pipe::Even, 2);
      b.branch(false, range.rows() == 0);
      if (range.rows() == 0) continue;
      if (fieldMissesTile(unrolled,
                          tableBytes.subspan(e * sizeof(FieldCullRecord), sizeof(FieldCullRecord)),
                          tile.frustum))
        continue;
      survivors.push_back({e, range, {}});
    }
  });
  for (const Survivor& s : survivors)
    summary.rectanglePixels +=
        std::uint64_t{s.range.rows()} * s.range.iterations() * kIterationPixels;
  if (!survivors.empty()) cullPerBlock(b, unrolled, mfc, tile, view, tableBytes, survivors);
  summary.decalsSurvived = static_cast<std::uint32_t>(survivors.size());
  summary.lsPeak = ls.used();
  ls.release(start);
  if (survivors.empty()) return summary;
  if (view.normal.empty() || view.ids.empty()) fetchNormals();
  start = ls.used();

  // ---- the survivors' records, and the normals and classes if they are not here yet ------
  const LsBuffer records =
      ls.allocate("decal records", survivors.size() * sizeof(DecalEvalRecord), 128);
  {
    std::vector<DmaListElement> list;
    for (const Survivor& s : survivors)
      list.push_back({static_cast<std::uint32_t>(sizeof(DecalEvalRecord)),
                      lowWord(decals.evalTableEa + Ea{s.entry} * sizeof(DecalEvalRecord))});
    const LsBuffer recordList =
        ls.allocate("decal record DMA list", list.size() * sizeof(DmaListElement), 16);
    mfc.getl(records, 0, highWord(decals.evalTableEa), placeList(ls, recordList, list),
             kTagDecalInputs, "decal records");
    mfc.waitTags(1u << kTagDecalInputs);
  }
  const std::span<const std::byte> recordBytes = ls.span<const std::byte>(records);
  const std::span<const DecalEvalRecord> recordOf = ls.span<const DecalEvalRecord>(records);

  for (std::uint32_t s = 0; s < survivors.size(); ++s) {
    const DecalEvalRecord& rec = recordOf[s];
    const std::string name = "decal " + std::to_string(rec.decal);
    const std::span<const std::byte> record =
        recordBytes.subspan(s * sizeof(DecalEvalRecord), sizeof(DecalEvalRecord));
    std::optional<DecalConstants<Unrolled<CountingMachine, kUnroll>>> constants;
    TexelWindow touched;
    computeSegment(b, mfc, name + ": touched texels", [&] {
      constants.emplace(unrolled, record, decals.onSelf, view.idLead);
      touched = touchedTexels(unrolled, *constants, view, survivors[s].blocks);
    });
    if (!touched.any) continue;
    for (const PassRange& r : touched.blocks)
      summary.pixelsEvaluated += std::uint64_t{r.rows()} * r.iterations() * kIterationPixels;
    // Scratch for this decal, freed when it is done: one slot for the largest window.
    const std::uint32_t mark = ls.used();
    const std::uint32_t free = ls.capacity() - ls.used();
    const std::vector<DecalWindow> windows = planDecalWindows(touched, free, name);
    std::uint32_t slotBlocks = 0, slotRows = 0;
    for (const DecalWindow& w : windows) {
      slotBlocks = std::max(slotBlocks, w.blocksX() * w.blocksY());
      slotRows = std::max(slotRows, w.blocksY());
    }
    const LsBuffer blockList =
        ls.allocate(name + " block DMA list", slotRows * sizeof(DmaListElement), 16);
    const LsBuffer blocks = ls.allocate(name + " DXT5 blocks", slotBlocks * kDxt5BlockBytes, 128);
    const LsBuffer texels =
        ls.allocate(name + " decoded texels", slotBlocks * 16 * kDxt5TexelBytes, 128);
    summary.lsPeak = std::max(summary.lsPeak, ls.used());
    for (const DecalWindow& w : windows) {
      // The window's block rows and columns: one list element per block row.
      const std::uint32_t nx = w.blocksX(), ny = w.blocksY();
      const std::string label = windows.size() == 1
                                    ? name
                                    : name + " blocks " + std::to_string(w.x0 / 4) + "-" +
                                          std::to_string(w.x1 / 4) + " x " +
                                          std::to_string(w.y0 / 4) + "-" + std::to_string(w.y1 / 4);
      std::vector<DmaListElement> list;
      for (std::uint32_t by = w.y0 / 4; by < w.y0 / 4 + ny; ++by)
        appendChunks(list, rec.blocksEa + Ea{by} * rec.blockPitch + Ea{w.x0 / 4} * kDxt5BlockBytes,
                     nx * kDxt5BlockBytes);
      mfc.getl(blocks, 0, highWord(rec.blocksEa), placeList(ls, blockList, list), kTagDecalBlocks,
               label + " blocks");
      mfc.waitTags(1u << kTagDecalBlocks);
      summary.blocksFetched += nx * ny;
      summary.blockBytes += nx * ny * kDxt5BlockBytes;
      const std::uint32_t rowPitch = 4 * nx * kDxt5TexelBytes;
      computeSegment(b, mfc, label + ": decode " + std::to_string(nx * ny) + " DXT5 blocks", [&] {
        const std::span<const std::byte> in = ls.span<const std::byte>(blocks);
        const std::span<std::byte> out = ls.span<std::byte>(texels);
        for (std::uint32_t y = 0; y < ny; ++y)
          for (std::uint32_t x = 0; x < nx; ++x)
            decodeDxt5Block(
                reinterpret_cast<const std::uint8_t*>(in.data()) + (y * nx + x) * kDxt5BlockBytes,
                reinterpret_cast<std::uint8_t*>(out.data()) + 4 * y * rowPitch +
                    4 * x * kDxt5TexelBytes,
                rowPitch);
        chargeDxt5Decode(b, nx * ny);
      });
      computeSegment(b, mfc, label + ": evaluate", [&] {
        evaluateDecal(unrolled, *constants, view, touched.blocks, ls.span<const std::byte>(texels),
                      w);
      });
      ++summary.windows;
    }
    ls.release(mark);
    ++summary.decalsApplied;
  }
  ls.release(start);
  return summary;
}

}  // namespace aof::spu
