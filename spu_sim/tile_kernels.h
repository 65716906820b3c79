// The loops a tile job runs over its local store, as templates over an Unrolled machine
// (two groups of 4 pixels per iteration, structure of arrays). Every loop body is
// branch-free: lanes outside the tile, the field's box or the texture window are computed
// like the others and dropped with sel, so a body's cycle count does not depend on the data
// and a loop costs fixed + rows * (perRow + iterations * perIteration) (kernel_costs.h).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "spu_sim/field_table.h"
#include "spu_sim/normal_packing.h"
#include "spu_sim/occlusion_kernel.h"
#include "spu_sim/unrolled_machine.h"

namespace aof::spu {

inline constexpr int kUnroll = 4;  // groups of 4 pixels per loop iteration (one per copy)
inline constexpr std::uint32_t kIterationPixels = 4 * kUnroll;
inline constexpr std::uint32_t kIterationBytes = 16 * kUnroll;      // of a 4-byte-per-pixel row
inline constexpr std::uint32_t kIterationClassBytes = 8 * kUnroll;  // of a row of 16-bit classes
static_assert(kUnroll % 2 == 0, "an iteration's classes are whole quadwords");
inline constexpr std::uint32_t kAccLeadBytes = 48;  // 3 spare groups before each AO-product row
inline constexpr float kNotReceiverDepth =
    3.0e38f;  // depth at or above: no receiver (+inf in memory)

// A sampled axis no longer than this has no direction: apply::kShortestAxis (apply/field_eval.h,
// where the reason is), which spu_engine.cpp checks it equals.
inline constexpr float kShortestAxis = 1.0f / 64.0f;

enum class Occlusion { Cone, Cap };

// One tile's buffers in the local store and its place on screen. Row r of an input lies at
// r * stride; iteration i of a row covers pixels [16 i, 16 i + 16) of the tile.
struct TileView {
  std::span<const std::byte> depth;   // float per pixel (+inf: no receiver)
  std::span<const std::byte> normal;  // packed octahedral word per pixel
  std::span<const std::byte> ids;     // 16-bit receiver class per pixel, pixel 0 at idLead
  std::span<std::byte> acc;           // float AO product per pixel, pixel 0 at kAccLeadBytes
  std::span<std::byte> ao;            // AO bytes, pixel 0 at aoLead
  std::uint32_t rows = 0;
  std::uint32_t iterations = 0;   // per row
  std::uint32_t inputStride = 0;  // bytes per row of depth and normal: iterations * kIterationBytes
  std::uint32_t idStride = 0;     // iterations * kIterationClassBytes + 16 (room for the lead)
  std::uint32_t idLead = 0;       // 0 or 8
  std::uint32_t accStride = 0;
  std::uint32_t aoStride = 0;     // aoQuadwords * 16
  std::uint32_t aoLead = 0;       // x0 mod 16: the AO row's first byte within its quadword
  std::uint32_t aoQuadwords = 0;  // per row
  // acc and ao hold rows up to a multiple of kUnroll (spare rows for the pack loop's copies).
  float x0 = 0, y0 = 0;  // the tile's first pixel
  // Pixel (x, y) sees along (x * rayScaleX + rayBiasX, y * rayScaleY + rayBiasY, -1).
  float rayScaleX = 0, rayBiasX = 0, rayScaleY = 0, rayBiasY = 0;
};

// Which rows and iterations of the tile a field pass covers (its screen rectangle).
struct PassRange {
  std::uint32_t rowBegin = 0, rowEnd = 0;
  std::uint32_t iterationBegin = 0, iterationEnd = 0;
  std::uint32_t rows() const { return rowEnd - rowBegin; }
  std::uint32_t iterations() const { return iterationEnd - iterationBegin; }
};

// The rows and iterations of a tile (anything with x0, y0, width, height in pixels) inside a
// cull record's screen rectangle; empty when none.  Fields and decals alike.
template <class Tile>
PassRange passRange(const FieldCullRecord& r, const Tile& g) {
  const std::int64_t x0 = std::max<std::int64_t>(r.screenX0, g.x0),
                     x1 = std::min<std::int64_t>(r.screenX1, g.x0 + g.width);
  const std::int64_t y0 = std::max<std::int64_t>(r.screenY0, g.y0),
                     y1 = std::min<std::int64_t>(r.screenY1, g.y0 + g.height);
  PassRange range;
  if (x0 >= x1 || y0 >= y1) return range;
  range.rowBegin = static_cast<std::uint32_t>(y0 - g.y0);
  range.rowEnd = static_cast<std::uint32_t>(y1 - g.y0);
  range.iterationBegin = static_cast<std::uint32_t>(x0 - g.x0) / kIterationPixels;
  const std::uint32_t span = static_cast<std::uint32_t>(x1 - g.x0);
  range.iterationEnd = (span + kIterationPixels - 1) / kIterationPixels;
  return range;
}

// The part of a field's texture in the local store: slices [z0, z1], rows [y0, y1] of each,
// full rows of x. A pixel belongs to this window when its lower trilinear corner lies in
// [ownY0, ownY1] x [ownZ0, ownZ1]; windows overlap by one row and slice, so the upper
// corner is then inside too.
struct TextureWindow {
  std::uint32_t y0 = 0, y1 = 0, z0 = 0, z1 = 0;
  std::uint32_t ownY0 = 0, ownY1 = 0, ownZ0 = 0, ownZ1 = 0;
  std::uint32_t sliceBytes = 0;  // (y1 - y0 + 1) * rowPitch
  std::uint32_t bytes() const { return sliceBytes * (z1 - z0 + 1); }
};

struct FieldPassSettings {
  float normalOffset = 0;  // voxels
  bool offsetAll = false;  // offset every receiver, not only the field's own object
  Occlusion model = Occlusion::Cap;
};

struct DepthBounds {
  float min = 0, max = 0;
  bool any = false;  // the tile has a receiver
};

// Voxel rows and slices the tile's receivers inside the box reach (lower and upper corners).
struct TouchedVoxels {
  bool any = false;
  std::uint32_t y0 = 0, y1 = 0, z0 = 0, z1 = 0;
};

// A tile's view frustum, for culling: receivers lie on rays with x in [rxMin, rxMax],
// y in [ryMin, ryMax] (per unit depth) at depths in [dMin, dMax].
struct TileFrustum {
  float rxMin = 0, rxMax = 0, ryMin = 0, ryMax = 0, dMin = 0, dMax = 0;
};

// What a culling block's frustum is made from.
struct BlockFrustumInputs {
  std::span<const std::byte> bounds;     // the block's (min, max, min, max) depth quadword
  float x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // its first and last pixel columns and rows
  float rayScaleX = 0, rayBiasX = 0, rayScaleY = 0, rayBiasY = 0;
};

namespace tile_detail {

// Lane-wise min or max of the copies and lanes of v, as a scalar.
template <class M, class Reduce>
float reduceLanes(M& m, const typename M::f4& v, Reduce&& reduce) {
  auto& b = m.base();
  auto r = v[0];
  for (int u = 1; u < M::kCopies; ++u) r = reduce(b, r, v[u]);
  r = reduce(b, r, b.shuffle(r, r, b.constU4(wordShufflePattern(2, 3, 0, 1))));
  r = reduce(b, r, b.shuffle(r, r, b.constU4(wordShufflePattern(1, 0, 3, 2))));
  return b.extract(r, 0);
}

// Copy u's 4 classes are the 8 bytes at idLead + 8 u of the iteration's classes, inside
// quadword (idLead + 8 u) / 16; these shuffle patterns move them into the low halves of the
// copy's words.
inline std::uint32_t classQuadword(std::uint32_t idLead, int copy) {
  return (idLead + 8 * copy) / 16;
}

template <class M>
typename M::u4 classPatterns(M& m, std::uint32_t idLead) {
  static_assert(M::kCopies == kUnroll);
  typename M::u4 out;
  for (int u = 0; u < M::kCopies; ++u) {
    std::array<std::uint32_t, 4> words{};
    for (std::uint32_t lane = 0; lane < 4; ++lane) {
      const std::uint32_t byte = (idLead + 8 * u) % 16 + 2 * lane;
      words[lane] = byte | (byte + 1) << 8 | 0x80u << 16 | 0x80u << 24;
    }
    out[u] = m.base().constU4(words);
  }
  return out;
}

// Pixel offsets (0,1,2,3), (4,5,6,7), ... of the copies within an iteration.
template <class M>
typename M::f4 copyPixelOffsets(M& m) {
  typename M::f4 out;
  for (int u = 0; u < M::kCopies; ++u) {
    const float p = 4.0f * u;
    out[u] = m.base().constF4(p, p + 1, p + 2, p + 3);
  }
  return out;
}

inline std::size_t inputOffset(const TileView& t, std::uint32_t row, std::uint32_t iteration) {
  return std::size_t{row} * t.inputStride + std::size_t{iteration} * kIterationBytes;
}
inline std::size_t accOffset(const TileView& t, std::uint32_t row, std::uint32_t iteration) {
  return std::size_t{row} * t.accStride + kAccLeadBytes + std::size_t{iteration} * kIterationBytes;
}

// The loop's bookkeeping the compiler emits: pointer and counter updates and the branch.
template <class M>
void iterationOverhead(M& m) {
  m.scalarOp(Pipe::Even, 2);
  m.branch(true);
}
template <class M>
void rangeOverhead(M& m) {
  m.scalarOp(Pipe::Even, 2);
  m.scalarOp(Pipe::Even, 2);
  m.branch(true);
}
template <class M>
void rowOverhead(M& m) {
  m.scalarOp(Pipe::Even, 2);
  m.scalarOp(Pipe::Even, 2);
  m.branch(true);
}

}  // namespace tile_detail

// ---- pass 1: depth bounds, and the AO product set to 1 --------------------------------------
template <class M>
DepthBounds depthBoundsPass(M& m, const TileView& t) {
  const auto notReceiver = m.splats(kNotReceiverDepth);
  const auto zero = m.splats(0.0f);
  const auto one = m.splats(1.0f);
  auto lo = notReceiver;
  auto hi = zero;
  for (std::uint32_t r = 0; r < t.rows; ++r) {
    tile_detail::rowOverhead(m);
    for (std::uint32_t i = 0; i < t.iterations; ++i) {
      const auto d = m.loadF4(t.depth, tile_detail::inputOffset(t, r, i), 16);
      lo = m.min(lo, d);
      hi = m.max(hi, m.sel(zero, d, m.cmpgt(notReceiver, d)));
      m.store(t.acc, tile_detail::accOffset(t, r, i), 16, one);
      tile_detail::iterationOverhead(m);
    }
  }
  DepthBounds bounds;
  bounds.min = tile_detail::reduceLanes(m, lo, [](auto& b, auto x, auto y) { return b.min(x, y); });
  bounds.max = tile_detail::reduceLanes(m, hi, [](auto& b, auto x, auto y) { return b.max(x, y); });
  bounds.any = bounds.min < kNotReceiverDepth;
  m.branch(false, !bounds.any);
  return bounds;
}

// ---- pass 1': depth bounds per culling block, for the tiles where a field survives -----------
// A block is kBlockRows rows of one iteration (16 pixels). Block (br, i) of the tile's blocks
// [blockRowBegin, blockRowEnd) x [iterationBegin, iterationEnd) gets one quadword at
// 16 (br * t.iterations + i) of `bounds`: (min, max, min, max) of its receivers' depth
// (min >= kNotReceiverDepth: none).
inline constexpr std::uint32_t kBlockRows = 8;

template <class M>
void blockBoundsPass(M& m, const TileView& t, std::span<std::byte> bounds,
                     std::uint32_t blockRowBegin, std::uint32_t blockRowEnd,
                     std::uint32_t iterationBegin, std::uint32_t iterationEnd) {
  auto& b = m.base();
  const auto notReceiver = m.splats(kNotReceiverDepth);
  const auto zero = m.splats(0.0f);
  const auto pairs = b.constU4(wordShufflePattern(0, 4, 0, 4));
  for (std::uint32_t br = blockRowBegin; br < blockRowEnd; ++br) {
    const std::uint32_t r0 = br * kBlockRows, r1 = std::min(r0 + kBlockRows, t.rows);
    for (std::uint32_t i = iterationBegin; i < iterationEnd; ++i) {
      tile_detail::rowOverhead(m);
      auto lo = notReceiver;
      auto hi = zero;
      for (std::uint32_t r = r0; r < r1; ++r) {
        const auto d = m.loadF4(t.depth, tile_detail::inputOffset(t, r, i), 16);
        lo = m.min(lo, d);
        hi = m.max(hi, m.sel(zero, d, m.cmpgt(notReceiver, d)));
        tile_detail::iterationOverhead(m);
      }
      auto l = lo[0], h = hi[0];
      for (int u = 1; u < M::kCopies; ++u) {
        l = b.min(l, lo[u]);
        h = b.max(h, hi[u]);
      }
      for (const auto& pattern : {wordShufflePattern(2, 3, 0, 1), wordShufflePattern(1, 0, 3, 2)}) {
        const auto p = b.constU4(pattern);
        l = b.min(l, b.shuffle(l, l, p));
        h = b.max(h, b.shuffle(h, h, p));
      }
      b.store(bounds, 16 * (std::size_t{br} * t.iterations + i), b.shuffle(l, h, pairs));
    }
  }
}

// A block's frustum, widened like the tile's (tile_job.cpp, tileFrustum) but by the larger of
// each pair's two rays: the rays through its outermost pixel centres, and its depth bounds.
template <class B>
TileFrustum blockFrustum(B& b, const BlockFrustumInputs& in) {
  const auto ray = b.madd(b.constF4(in.x0, in.x1, in.y0, in.y1),
                          b.constF4(in.rayScaleX, in.rayScaleX, in.rayScaleY, in.rayScaleY),
                          b.constF4(in.rayBiasX, in.rayBiasX, in.rayBiasY, in.rayBiasY));
  const auto swapped = b.shuffle(ray, ray, b.constU4(wordShufflePattern(1, 0, 3, 2)));
  const auto magnitude = b.splats(std::uint32_t{0x7fffffff});
  const auto size =
      b.max(b.asF4(b.bitAnd(b.asU4(ray), magnitude)), b.asF4(b.bitAnd(b.asU4(swapped), magnitude)));
  const auto widen = b.madd(size, b.splats(1e-4f), b.splats(1e-4f));
  const auto lo = b.sub(b.min(ray, swapped), widen);
  const auto hi = b.add(b.max(ray, swapped), widen);
  const auto depth =
      b.mul(b.loadF4(in.bounds, 0), b.constF4(1.0f - 1e-4f, 1.0f + 1e-4f, 1.0f, 1.0f));
  TileFrustum f;
  f.rxMin = b.extract(lo, 0);
  f.rxMax = b.extract(hi, 0);
  f.ryMin = b.extract(lo, 2);
  f.ryMax = b.extract(hi, 2);
  f.dMin = b.extract(depth, 0);
  f.dMax = b.extract(depth, 1);
  return f;
}

// ---- pass 2: does a field's box miss the tile's frustum? -------------------------------------
// Separating planes: the box (its 8 corners) misses the tile when all corners lie outside
// one of the tile's 4 side planes or its near or far depth plane, or when the frustum's 8
// corners (its outermost rays at its depth bounds) all lie outside one of the box's 6 face
// planes. Conservative.
template <class M>
bool fieldMissesTile(M& m, std::span<const std::byte> cullRecord, const TileFrustum& f) {
  auto& b = m.base();
  const auto zero = b.splats(0.0f);
  // Side planes in lanes (left, right, bottom, top), depth planes in (near, far, -, -):
  // dist = a X + b Y + c Z + e, outside where negative (the camera looks down -Z).
  const auto sideA = b.constF4(1, -1, 0, 0);
  const auto sideB = b.constF4(0, 0, 1, -1);
  const auto sideC = b.constF4(f.rxMin, -f.rxMax, f.ryMin, -f.ryMax);
  const auto depthC = b.constF4(-1, 1, 0, 0);
  const auto depthE = b.constF4(-f.dMin, f.dMax, 1, 1);
  auto sideOut = b.constU4(0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu);
  auto depthOut = sideOut;
  auto corners = [&](std::size_t offset) {
    return std::array{b.loadF4(cullRecord, offset), b.loadF4(cullRecord, offset + 16)};
  };
  const auto xs = corners(offsetof(FieldCullRecord, cornerX));
  const auto ys = corners(offsetof(FieldCullRecord, cornerY));
  const auto zs = corners(offsetof(FieldCullRecord, cornerZ));
  for (int half = 0; half < 2; ++half) {
    for (int lane = 0; lane < 4; ++lane) {
      const auto x = b.splatLane(xs[half], lane);
      const auto y = b.splatLane(ys[half], lane);
      const auto z = b.splatLane(zs[half], lane);
      const auto side = b.madd(sideA, x, b.madd(sideB, y, b.mul(sideC, z)));
      sideOut = b.bitAnd(sideOut, b.cmpgt(zero, side));
      depthOut = b.bitAnd(depthOut, b.cmpgt(zero, b.madd(depthC, z, depthE)));
    }
  }
  // The box is a parallelepiped in camera space with edges e_i = corner(1 << i) - corner(0),
  // in lanes i = 0..2 (lane 3: a zero edge, which never separates). The slab of axis i is
  // n_i . p in [n_i . c0 + min(0, n_i . e_i), n_i . c0 + max(0, n_i . e_i)], with
  // n_i = e_{i+1} x e_{i+2}, widened by 1e-3 |n_i|_1 (|c0|_1 + sum |e_j|_1) for the rounding
  // of the corners and of the jobs' own box test.
  const auto c0x = b.splatLane(xs[0], 0), c0y = b.splatLane(ys[0], 0), c0z = b.splatLane(zs[0], 0);
  const auto pick = b.constU4(wordShufflePattern(1, 2, 4, 0));
  const auto ex = b.sub(b.shuffle(xs[0], xs[1], pick), c0x);
  const auto ey = b.sub(b.shuffle(ys[0], ys[1], pick), c0y);
  const auto ez = b.sub(b.shuffle(zs[0], zs[1], pick), c0z);
  const auto r1 = b.constU4(wordShufflePattern(1, 2, 0, 3)),
             r2 = b.constU4(wordShufflePattern(2, 0, 1, 3));
  const auto ex1 = b.shuffle(ex, ex, r1), ex2 = b.shuffle(ex, ex, r2);
  const auto ey1 = b.shuffle(ey, ey, r1), ey2 = b.shuffle(ey, ey, r2);
  const auto ez1 = b.shuffle(ez, ez, r1), ez2 = b.shuffle(ez, ez, r2);
  const auto nx = b.msub(ey1, ez2, b.mul(ez1, ey2));
  const auto ny = b.msub(ez1, ex2, b.mul(ex1, ez2));
  const auto nz = b.msub(ex1, ey2, b.mul(ey1, ex2));
  const auto base = b.madd(nz, c0z, b.madd(ny, c0y, b.mul(nx, c0x)));
  const auto extent = b.madd(nz, ez, b.madd(ny, ey, b.mul(nx, ex)));
  const auto magnitude = b.splats(std::uint32_t{0x7fffffff});
  auto abs = [&](auto v) { return b.asF4(b.bitAnd(b.asU4(v), magnitude)); };
  const auto nAbs = b.add(b.add(abs(nx), abs(ny)), abs(nz));
  auto eAbs = b.add(b.add(abs(ex), abs(ey)), abs(ez));
  eAbs = b.add(eAbs, b.shuffle(eAbs, eAbs, b.constU4(wordShufflePattern(2, 3, 0, 1))));
  eAbs = b.add(eAbs, b.shuffle(eAbs, eAbs, b.constU4(wordShufflePattern(1, 0, 3, 2))));
  const auto reach = b.add(b.add(b.add(abs(c0x), abs(c0y)), abs(c0z)), eAbs);
  const auto tol = b.mul(b.mul(nAbs, reach), b.splats(1e-3f));
  const auto lo = b.sub(b.add(base, b.min(extent, zero)), tol);
  const auto hi = b.add(b.add(base, b.max(extent, zero)), tol);
  // The frustum's corners: (rx d, ry d, -d) for rx, ry, d at the frustum's bounds.
  const auto rxd = b.mul(b.constF4(f.rxMin, f.rxMax, f.rxMin, f.rxMax),
                         b.constF4(f.dMin, f.dMin, f.dMax, f.dMax));
  const auto ryd = b.mul(b.constF4(f.ryMin, f.ryMax, f.ryMin, f.ryMax),
                         b.constF4(f.dMin, f.dMin, f.dMax, f.dMax));
  auto below = b.constU4(0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu);
  auto above = below;
  for (int k = 0; k < 2; ++k) {
    const auto zPart = b.mul(nz, b.splats(k == 0 ? -f.dMin : -f.dMax));
    const std::array yzPart{b.madd(ny, b.splatLane(ryd, 2 * k), zPart),
                            b.madd(ny, b.splatLane(ryd, 1 + 2 * k), zPart)};
    for (int i = 0; i < 2; ++i) {
      const auto xPart = b.splatLane(rxd, i + 2 * k);
      for (int j = 0; j < 2; ++j) {
        const auto d = b.madd(nx, xPart, yzPart[j]);
        below = b.bitAnd(below, b.cmpgt(lo, d));
        above = b.bitAnd(above, b.cmpgt(d, hi));
      }
    }
  }
  auto any = b.bitOr(b.bitOr(sideOut, depthOut), b.bitOr(below, above));
  any = b.bitOr(any, b.shuffle(any, any, b.constU4(wordShufflePattern(2, 3, 0, 1))));
  any = b.bitOr(any, b.shuffle(any, any, b.constU4(wordShufflePattern(1, 0, 3, 2))));
  const bool misses = b.extract(any, 0) != 0;
  b.branch(false, misses);
  return misses;
}

// One entry of a cull loop, as the jobs run it: the scalar rectangle (or empty-block) test and
// its branch, then for a block its frustum, then the frustum test.
enum class Cull : std::uint8_t { Outside, Missed, Hit };

template <class M>
Cull cullEntry(M& m, bool outside, std::span<const std::byte> cullRecord, const TileFrustum& f) {
  auto& b = m.base();
  for (int op = 0; op < 4; ++op) b.scalarOp(Pipe::Even, 2);
  b.branch(false, outside);
  if (outside) return Cull::Outside;
  return fieldMissesTile(m, cullRecord, f) ? Cull::Missed : Cull::Hit;
}

// `empty`: the block holds no receiver (its bounds are then not read).
template <class M>
Cull cullBlock(M& m, bool empty, const BlockFrustumInputs& in,
               std::span<const std::byte> cullRecord) {
  auto& b = m.base();
  for (int op = 0; op < 4; ++op) b.scalarOp(Pipe::Even, 2);
  b.branch(false, empty);
  if (empty) return Cull::Outside;
  return fieldMissesTile(m, cullRecord, blockFrustum(b, in)) ? Cull::Missed : Cull::Hit;
}

// ---- the per-field part shared by passes 3 and 4 ---------------------------------------------
template <class M>
struct FieldConstants {
  using f4 = typename M::f4;
  using u4 = typename M::u4;

  FieldConstants(M& m, std::span<const std::byte> record, const FieldPassSettings& s) : k(m) {
    auto& b = m.base();
    auto splat = [&](std::size_t offset, int lane) {
      return M::share(b.splatLane(b.loadF4(record, offset), lane));
    };
    for (int r = 0; r < 3; ++r) {
      const std::size_t row = offsetof(FieldEvalRecord, objectFromCamera) + 16 * r;
      m0[r] = splat(row, 0);
      m1[r] = splat(row, 1);
      m2[r] = splat(row, 2);
      t[r] = splat(row, 3);
      boxMin[r] = splat(offsetof(FieldEvalRecord, boxMin), r);
      boxMax[r] = splat(offsetof(FieldEvalRecord, boxMax), r);
      gridScale[r] = splat(offsetof(FieldEvalRecord, gridScale), r);
      gridBias[r] = splat(offsetof(FieldEvalRecord, gridBias), r);
      gridMax[r] = splat(offsetof(FieldEvalRecord, gridMax), r);
      for (int c = 0; c < 3; ++c) {
        normalToVoxel[r][c] = splat(offsetof(FieldEvalRecord, normalToVoxel) + 16 * r, c);
        axisToWorld[r][c] = splat(offsetof(FieldEvalRecord, axisToWorld) + 16 * r, c);
      }
    }
    static_assert(offsetof(FieldEvalRecord, slicePitch) == 240 &&
                  offsetof(FieldEvalRecord, selfFirst) == 244 &&
                  offsetof(FieldEvalRecord, selfLast) == 248);
    const auto words = b.loadU4(record, offsetof(FieldEvalRecord, slicePitch));
    selfFirst = M::share(b.splatLane(words, 1));
    selfLast = M::share(b.splatLane(words, 2));
    notReceiver = m.splats(kNotReceiverDepth);
    inverseSnormMax = m.splats(1.0f / kSnorm16Max);
    offset = m.splats(s.normalOffset);
    offsetAll = m.splats(s.offsetAll ? 0xffffffffu : 0u);
  }

  MathConstants<M> k;
  f4 m0[3], m1[3], m2[3], t[3];
  f4 boxMin[3], boxMax[3], gridScale[3], gridBias[3], gridMax[3];
  f4 normalToVoxel[3][3], axisToWorld[3][3];
  u4 selfFirst, selfLast, offsetAll;
  f4 notReceiver, inverseSnormMax, offset;
};

// Per row: q_i = d (m_i0 rx + m_i1 ry - m_i2) + t_i, so the ry part is made once a row.
template <class M>
struct RowConstants {
  typename M::f4 b[3];
  typename M::f4 px;  // the pixel x of the row's first iteration, per lane
};

template <class M>
RowConstants<M> rowConstants(M& m, const FieldConstants<M>& c, const TileView& t, std::uint32_t row,
                             std::uint32_t iterationBegin, const typename M::f4& copyOffsets) {
  RowConstants<M> rc;
  const auto ry = m.splats((t.y0 + static_cast<float>(row)) * t.rayScaleY + t.rayBiasY);
  for (int i = 0; i < 3; ++i) rc.b[i] = m.msub(c.m1[i], ry, c.m2[i]);
  rc.px =
      m.add(m.splats(t.x0 + static_cast<float>(iterationBegin * kIterationPixels)), copyOffsets);
  return rc;
}

// A receiver's continuous grid position, with the normal and the box test.
template <class M>
struct GridPoint {
  typename M::f4 g[3];
  Vec3<M> n;
  typename M::u4 inside;  // a receiver inside the box
};

// px: the lanes' pixel x; the loop steps it by kIterationPixels an iteration.
// The operations are those of the plain statement (one axis after the other), issued breadth
// first: the three axes' steps, the normal's decode and the class test are independent chains,
// so each float op is followed by another chain's op before its result is used (as a list
// scheduler orders them), and the 6-cycle float latency is hidden. The results are the same bits.
template <class M>
GridPoint<M> gridPoint(M& m, const FieldConstants<M>& c, const TileView& t,
                       const RowConstants<M>& rc, const typename M::f4& px, std::uint32_t row,
                       std::uint32_t iteration, const typename M::u4& classPatterns,
                       const typename M::f4& rayScaleX, const typename M::f4& rayBiasX) {
  const auto& k = c.k;
  auto& b = m.base();
  GridPoint<M> p;
  const std::size_t at = tile_detail::inputOffset(t, row, iteration);
  const auto depth = m.loadF4(t.depth, at, 16);
  const auto packed = m.asI4(m.loadU4(t.normal, at, 16));
  const std::size_t idAt =
      std::size_t{row} * t.idStride + std::size_t{iteration} * kIterationClassBytes;
  std::array<typename M::Base::u4, kIterationClassBytes / 16 + 1> quadwords;
  for (std::size_t j = 0; j < quadwords.size(); ++j) quadwords[j] = b.loadU4(t.ids, idAt + 16 * j);
  typename M::u4 source;
  for (int u = 0; u < M::kCopies; ++u)
    source[u] = quadwords[tile_detail::classQuadword(t.idLead, u)];

  const auto rx = m.madd(px, rayScaleX, rayBiasX);
  const auto receiver = m.cmpgt(c.notReceiver, depth);
  const auto xWord = m.sl(packed, 16);
  const auto d = m.sel(k.zero, depth, receiver);  // keeps the arithmetic finite
  typename M::f4 a[3], q[3];
  for (int i = 0; i < 3; ++i) a[i] = m.madd(c.m0[i], rx, rc.b[i]);
  const auto yInt = m.sr(packed, 16);
  const auto xInt = m.sr(xWord, 16);
  for (int i = 0; i < 3; ++i) q[i] = m.madd(d, a[i], c.t[i]);
  const auto classes = m.shuffle(source, source, classPatterns);
  auto nx = m.convtf(xInt);
  auto ny = m.convtf(yInt);
  for (int i = 0; i < 3; ++i) p.g[i] = m.madd(q[i], c.gridScale[i], c.gridBias[i]);
  nx = m.mul(nx, c.inverseSnormMax);
  ny = m.mul(ny, c.inverseSnormMax);
  typename M::u4 outside{};
  for (int i = 0; i < 3; ++i) {
    const auto out = m.bitOr(m.cmpgt(c.boxMin[i], q[i]), m.cmpgt(q[i], c.boxMax[i]));
    outside = i == 0 ? out : m.bitOr(outside, out);
  }
  p.inside = m.andc(receiver, outside);
  const auto self = m.nor(m.cmpgt(c.selfFirst, classes), m.cmpgt(classes, c.selfLast));
  const auto offsetLanes = m.bitOr(self, c.offsetAll);

  // decodeOctahedral (normal_packing.h), the same steps.
  const auto nz = m.sub(m.sub(k.one, absolute(m, k, nx)), absolute(m, k, ny));
  const auto fold = m.max(m.sub(k.zero, nz), k.zero);
  nx = m.sub(nx, m.asF4(m.bitOr(m.asU4(fold), m.bitAnd(m.asU4(nx), k.sign))));
  ny = m.sub(ny, m.asF4(m.bitOr(m.asU4(fold), m.bitAnd(m.asU4(ny), k.sign))));
  const auto zz = m.mul(nz, nz);
  const auto yyzz = m.madd(ny, ny, zz);
  const auto nLength2 = m.madd(nx, nx, yyzz);
  // reciprocalSqrt (simd_math.h), the same steps.
  const auto y0 = m.rsqrte(nLength2);
  const auto halfX = m.mul(nLength2, k.half);
  const auto halfXy0 = m.mul(halfX, y0);
  const auto e = m.nmsub(halfXy0, y0, k.half);
  const auto inverseLength = m.madd(y0, e, y0);
  p.n = {m.mul(nx, inverseLength), m.mul(ny, inverseLength), m.mul(nz, inverseLength)};

  typename M::f4 v[3];
  for (int i = 0; i < 3; ++i) v[i] = m.mul(c.normalToVoxel[i][2], p.n.z);
  for (int i = 0; i < 3; ++i) v[i] = m.madd(c.normalToVoxel[i][1], p.n.y, v[i]);
  for (int i = 0; i < 3; ++i) v[i] = m.madd(c.normalToVoxel[i][0], p.n.x, v[i]);
  const auto length2 = m.madd(v[0], v[0], m.madd(v[1], v[1], m.mul(v[2], v[2])));
  const auto scale =
      m.sel(k.zero, m.mul(c.offset, reciprocalSqrt(m, k, m.max(length2, k.tiny))), offsetLanes);
  for (int i = 0; i < 3; ++i) p.g[i] = m.madd(v[i], scale, p.g[i]);
  for (int i = 0; i < 3; ++i) p.g[i] = clamp(m, p.g[i], k.zero, c.gridMax[i]);
  return p;
}

// ---- pass 3: the voxel rows and slices a field's receivers in this tile touch ---------------
// Only for a field whose texture does not fit: it decides which slabs to stream.
template <class M>
TouchedVoxels touchedVoxelsPass(M& m, const TileView& t, std::span<const std::byte> record,
                                const PassRange& range, const FieldPassSettings& s) {
  const FieldConstants<M> c(m, record, s);
  const auto patterns = tile_detail::classPatterns(m, t.idLead);
  const auto copyOffsets = tile_detail::copyPixelOffsets(m);
  const auto rayScaleX = m.splats(t.rayScaleX), rayBiasX = m.splats(t.rayBiasX);
  const auto step = m.splats(static_cast<float>(kIterationPixels));
  const auto none = m.splats(-1.0f);
  auto yLo = c.notReceiver, zLo = c.notReceiver, yHi = none, zHi = none;
  for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
    tile_detail::rowOverhead(m);
    const RowConstants<M> rc = rowConstants(m, c, t, r, range.iterationBegin, copyOffsets);
    auto px = rc.px;
    for (std::uint32_t i = range.iterationBegin; i < range.iterationEnd; ++i) {
      const GridPoint<M> p = gridPoint(m, c, t, rc, px, r, i, patterns, rayScaleX, rayBiasX);
      px = m.add(px, step);
      const auto y0 = m.convtf(m.convts(p.g[1]));
      const auto z0 = m.convtf(m.convts(p.g[2]));
      const auto y1 = m.min(m.add(y0, c.k.one), c.gridMax[1]);
      const auto z1 = m.min(m.add(z0, c.k.one), c.gridMax[2]);
      yLo = m.min(yLo, m.sel(c.notReceiver, y0, p.inside));
      zLo = m.min(zLo, m.sel(c.notReceiver, z0, p.inside));
      yHi = m.max(yHi, m.sel(none, y1, p.inside));
      zHi = m.max(zHi, m.sel(none, z1, p.inside));
      tile_detail::iterationOverhead(m);
    }
  }
  auto mn = [](auto& b, auto x, auto y) { return b.min(x, y); };
  auto mx = [](auto& b, auto x, auto y) { return b.max(x, y); };
  TouchedVoxels touched;
  const float y1 = tile_detail::reduceLanes(m, yHi, mx);
  touched.any = y1 >= 0;
  m.branch(false, !touched.any);
  if (!touched.any) return touched;
  touched.y0 = static_cast<std::uint32_t>(tile_detail::reduceLanes(m, yLo, mn));
  touched.y1 = static_cast<std::uint32_t>(y1);
  touched.z0 = static_cast<std::uint32_t>(tile_detail::reduceLanes(m, zLo, mn));
  touched.z1 = static_cast<std::uint32_t>(tile_detail::reduceLanes(m, zHi, mx));
  return touched;
}

// ---- pass 4: one field (or one window of it) multiplied into the AO product -------------------
// The field's part of the tile is a list of ranges (the culling blocks its box may touch,
// runs of them per block row); the per-field set-up is made once for all of them.
template <class M>
void evaluateFieldPass(M& m, const TileView& t, std::span<const std::byte> record,
                       std::span<const std::byte> texture, const TextureWindow& w,
                       std::span<const PassRange> ranges, const FieldPassSettings& s) {
  const FieldConstants<M> c(m, record, s);
  const auto& k = c.k;
  auto& b = m.base();
  const auto patterns = tile_detail::classPatterns(m, t.idLead);
  const auto copyOffsets = tile_detail::copyPixelOffsets(m);
  const auto rayScaleX = m.splats(t.rayScaleX), rayBiasX = m.splats(t.rayBiasX);
  const auto step = m.splats(static_cast<float>(kIterationPixels));
  static_assert(offsetof(FieldEvalRecord, rowPitch) == offsetof(FieldEvalRecord, res) + 12);
  const auto words = b.loadU4(record, offsetof(FieldEvalRecord, res));
  const auto rowPitch = M::share(b.convtf(b.splatLane(words, 3)));
  const auto sliceBytes = m.splats(static_cast<float>(w.sliceBytes));
  const auto four = m.splats(4.0f);
  const auto wy0 = m.splats(static_cast<float>(w.y0)), wy1 = m.splats(static_cast<float>(w.y1));
  const auto wz0 = m.splats(static_cast<float>(w.z0)), wz1 = m.splats(static_cast<float>(w.z1));
  const auto ownY0 = m.splats(static_cast<float>(w.ownY0)),
             ownY1 = m.splats(static_cast<float>(w.ownY1));
  const auto ownZ0 = m.splats(static_cast<float>(w.ownZ0)),
             ownZ1 = m.splats(static_cast<float>(w.ownZ1));
  // base = z0 * sliceBytes + y0 * rowPitch + x0 * 4 - (w.z0 * sliceBytes + w.y0 * rowPitch)
  const auto originBias = m.sub(k.zero, m.madd(wz0, sliceBytes, m.mul(wy0, rowPitch)));
  // A texel byte v becomes the float 1 + v / 2^15 by one shuffle: v into bits 8..15 of the
  // word 0x3f800000 (1.0f). Then L - 1 = v / 2^15 exactly, and every lerp below is the lerp of
  // the byte values scaled by 2^-15, exactly, so the result has the same bits as converting
  // the bytes with cuflt (an even-pipe instruction per corner and channel) and lerping those.
  const auto twoOver255 = m.splats(2.0f / 255.0f * 32768.0f);  // the float 2/255, times 2^15
  const auto inverse255 = m.splats(1.0f / 255.0f * 32768.0f);
  const auto axisFloor = m.splats(kShortestAxis * kShortestAxis);  // exact: a power of two
  const auto oneBits = m.splats(std::uint32_t{0x3f800000u});
  // Byte ch of each texel word into bits 8..15 of a word 0x3f80??00.
  typename M::u4 channel[4];
  for (std::uint32_t ch = 0; ch < 4; ++ch) {
    std::array<std::uint32_t, 4> pattern{};
    for (std::uint32_t lane = 0; lane < 4; ++lane)
      pattern[lane] =
          0x80u | (4 * lane + ch) << 8 | (16 + 4 * lane + 2) << 16 | (16 + 4 * lane + 3) << 24;
    channel[ch] = m.constU4(pattern);
  }

  for (const PassRange& range : ranges) {
    tile_detail::rangeOverhead(m);
    for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
      tile_detail::rowOverhead(m);
      const RowConstants<M> rc = rowConstants(m, c, t, r, range.iterationBegin, copyOffsets);
      auto px = rc.px;
      for (std::uint32_t i = range.iterationBegin; i < range.iterationEnd; ++i) {
        const GridPoint<M> p = gridPoint(m, c, t, rc, px, r, i, patterns, rayScaleX, rayBiasX);
        px = m.add(px, step);
        // Lower corner, fractions, ownership and the corners' byte offsets, breadth first.
        typename M::f4 lower[3], frac[3];
        typename M::i4 lowerInt[3];
        for (int a = 0; a < 3; ++a) lowerInt[a] = m.convts(p.g[a]);
        for (int a = 0; a < 3; ++a) lower[a] = m.convtf(lowerInt[a]);  // floor: g >= 0
        for (int a = 0; a < 3; ++a) frac[a] = m.sub(p.g[a], lower[a]);
        auto base = m.madd(lower[0], four, originBias);
        const auto upperX1 = m.add(lower[0], k.one);
        const auto owned = m.nor(m.bitOr(m.cmpgt(ownY0, lower[1]), m.cmpgt(lower[1], ownY1)),
                                 m.bitOr(m.cmpgt(ownZ0, lower[2]), m.cmpgt(lower[2], ownZ1)));
        const auto live = m.bitAnd(p.inside, owned);
        // Lanes this window does not own are clamped into it so that their loads stay in it.
        lower[1] = clamp(m, lower[1], wy0, wy1);
        lower[2] = clamp(m, lower[2], wz0, wz1);
        const auto upperY1 = m.add(lower[1], k.one);
        const auto upperZ1 = m.add(lower[2], k.one);
        base = m.madd(lower[1], rowPitch, base);
        const auto upperX = m.min(upperX1, c.gridMax[0]);
        const auto upperY = m.min(upperY1, wy1);
        const auto upperZ = m.min(upperZ1, wz1);
        base = m.madd(lower[2], sliceBytes, base);
        const auto spanX = m.sub(upperX, lower[0]);
        const auto spanY = m.sub(upperY, lower[1]);
        const auto spanZ = m.sub(upperZ, lower[2]);
        const auto o000 = m.convts(base);
        const auto bytesX = m.mul(spanX, four);
        const auto bytesY = m.mul(spanY, rowPitch);
        const auto bytesZ = m.mul(spanZ, sliceBytes);
        const auto dx = m.convts(bytesX);
        const auto dy = m.convts(bytesY);
        const auto dz = m.convts(bytesZ);
        const auto o010 = m.add(o000, dy);
        const auto o001 = m.add(o000, dz);
        const auto o011 = m.add(o001, dy);
        const std::array<typename M::i4, 8> corner = {o000, m.add(o000, dx), o010, m.add(o010, dx),
                                                      o001, m.add(o001, dx), o011, m.add(o011, dx)};
        std::array<typename M::u4, 8> texel;
        for (int j = 0; j < 8; ++j) texel[j] = m.gather4(texture, m.asU4(corner[j]));

        // Trilinear per channel, the channels in lockstep (independent chains): corner pair
        // j's x lerp right after its texels are converted, then the y and z lerps.
        // Software-pipelined over the corner pairs: pair j's 8 shuffles (odd pipe) issue
        // alternating with pair j-1's subtractions and lerps (even pipe), so they dual-issue.
        typename M::f4 x[4][4];
        typename M::f4 l[2][2][4];  // [j % 2][corner of the pair][channel]
        typename M::f4 v0[4], dv[4];
        for (int j = 0; j <= 4; ++j) {
          for (int e = 0; e < 12; ++e) {
            const bool even = j > 0, odd = j < 4 && e < 8;
            if (!even && !odd) break;
            m.interleave(
                [&](int u) {
                  if (!even) return;
                  const auto& lp = l[(j - 1) % 2];
                  const int ch = e % 4;
                  if (e < 4)
                    v0[ch][u] = b.sub(lp[0][ch][u], k.one[u]);  // v0 / 2^15, exact
                  else if (e < 8)
                    dv[ch][u] = b.sub(lp[1][ch][u], lp[0][ch][u]);  // exact
                  else
                    x[ch][j - 1][u] = b.madd(frac[0][u], dv[ch][u], v0[ch][u]);
                },
                [&](int u) {
                  if (!odd) return;
                  const int which = e % 2, ch = e / 2;
                  l[j % 2][which][ch][u] =
                      b.asF4(b.shuffle(texel[2 * j + which][u], oneBits[u], channel[ch][u]));
                });
          }
        }
        typename M::f4 dy0[4], dy1[4], y0[4], y1[4], value[4];
        for (int ch = 0; ch < 4; ++ch) {
          dy0[ch] = m.sub(x[ch][1], x[ch][0]);
          dy1[ch] = m.sub(x[ch][3], x[ch][2]);
        }
        for (int ch = 0; ch < 4; ++ch) {
          y0[ch] = m.madd(frac[1], dy0[ch], x[ch][0]);
          y1[ch] = m.madd(frac[1], dy1[ch], x[ch][2]);
        }
        for (int ch = 0; ch < 4; ++ch) dy0[ch] = m.sub(y1[ch], y0[ch]);
        for (int ch = 0; ch < 4; ++ch) value[ch] = m.madd(frac[2], dy0[ch], y0[ch]);
        typename M::f4 axis[3];
        for (int a = 0; a < 3; ++a) axis[a] = m.madd(value[a], twoOver255, k.minusOne);
        const auto A = m.mul(value[3], inverse255);
        typename M::f4 world[3];
        for (int a = 0; a < 3; ++a) world[a] = m.mul(c.axisToWorld[a][2], axis[2]);
        auto axisLength2 = m.mul(axis[2], axis[2]);
        for (int a = 0; a < 3; ++a) world[a] = m.madd(c.axisToWorld[a][1], axis[1], world[a]);
        axisLength2 = m.madd(axis[1], axis[1], axisLength2);
        for (int a = 0; a < 3; ++a) world[a] = m.madd(c.axisToWorld[a][0], axis[0], world[a]);
        axisLength2 = m.madd(axis[0], axis[0], axisLength2);
        auto worldLength2 = m.mul(world[2], world[2]);
        auto nDotAxis = m.mul(p.n.z, world[2]);
        worldLength2 = m.madd(world[1], world[1], worldLength2);
        nDotAxis = m.madd(p.n.y, world[1], nDotAxis);
        worldLength2 = m.madd(world[0], world[0], worldLength2);
        nDotAxis = m.madd(p.n.x, world[0], nDotAxis);
        const auto hasAxis =
            m.bitAnd(m.cmpgt(axisLength2, axisFloor), m.cmpgt(worldLength2, k.zero));
        const auto cosB = m.sel(
            k.zero, m.mul(nDotAxis, reciprocalSqrt(m, k, m.max(worldLength2, k.tiny))), hasAxis);
        const auto o = s.model == Occlusion::Cap ? capOcclusionKernel(m, k, A, cosB)
                                                 : coneOcclusionKernel(m, k, A, cosB);
        const std::size_t accAt = tile_detail::accOffset(t, r, i);
        const auto acc = m.loadF4(t.acc, accAt, 16);
        m.store(t.acc, accAt, 16, m.nmsub(acc, m.sel(k.zero, o, live), acc));
        tile_detail::iterationOverhead(m);
      }
    }
  }
}

// ---- pass 5: the AO product to bytes, 16 pixels per quadword ---------------------------------
// Output quadword q of a row holds tile pixels [16 q - aoLead, 16 q - aoLead + 16), so that
// the row's bytes sit in the local store at the same offset mod 16 as in main memory (the
// DMA rule); the AO product rows keep 3 spare groups in front for q = 0. The copies take
// kUnroll consecutive rows (the buffers have spare rows up to a multiple of kUnroll).
template <class M>
void packPass(M& m, const TileView& t) {
  const auto zero = m.splats(0.0f), one = m.splats(1.0f);
  const auto scale = m.splats(255.0f), rounding = m.splats(0.5f);
  const auto lowBytes = m.constU4({0x0c080400u, 0x1c181410u, 0x80808080u, 0x80808080u});
  const auto halves = m.constU4({0x03020100u, 0x07060504u, 0x13121110u, 0x17161514u});
  const std::uint32_t leadGroups = t.aoLead / 4;
  for (std::uint32_t r = 0; r < t.rows; r += M::kCopies) {
    tile_detail::rowOverhead(m);
    for (std::uint32_t q = 0; q < t.aoQuadwords; ++q) {
      const std::size_t at = std::size_t{r} * t.accStride + (4 * q + 3 - leadGroups) * 16;
      std::array<typename M::u4, 4> bytes;
      for (std::size_t j = 0; j < 4; ++j) {
        const auto v = clamp(m, m.loadF4(t.acc, at + 16 * j, t.accStride), zero, one);
        bytes[j] = m.convtu(m.madd(v, scale, rounding));
      }
      const auto lo = m.shuffle(bytes[0], bytes[1], lowBytes);
      const auto hi = m.shuffle(bytes[2], bytes[3], lowBytes);
      m.store(t.ao, std::size_t{r} * t.aoStride + 16 * q, t.aoStride, m.shuffle(lo, hi, halves));
      tile_detail::iterationOverhead(m);
    }
  }
}

// ---- pass 5': no field touched the tile: every AO byte is 255 ----------------------------------
template <class M>
void fillPass(M& m, const TileView& t) {
  const auto ones = m.splats(0xffffffffu);
  for (std::uint32_t r = 0; r < t.rows; r += M::kCopies) {
    tile_detail::rowOverhead(m);
    for (std::uint32_t q = 0; q < t.aoQuadwords; ++q) {
      m.store(t.ao, std::size_t{r} * t.aoStride + 16 * q, t.aoStride, ones);
      tile_detail::iterationOverhead(m);
    }
  }
}

}  // namespace aof::spu
