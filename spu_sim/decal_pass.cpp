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

// The rows and 16-pixel iterations of the tile inside a screen rectangle; empty when none.
PassRange passRange(const FieldCullRecord& r, const DecalTile& g) {
  const std::int64_t x0 = std::max<std::int64_t>(r.screenX0, g.x0),
                     x1 = std::min<std::int64_t>(r.screenX1, g.x0 + g.width);
  const std::int64_t y0 = std::max<std::int64_t>(r.screenY0, g.y0),
                     y1 = std::min<std::int64_t>(r.screenY1, g.y0 + g.height);
  PassRange range;
  if (x0 >= x1 || y0 >= y1) return range;
  range.rowBegin = static_cast<std::uint32_t>(y0 - g.y0);
  range.rowEnd = static_cast<std::uint32_t>(y1 - g.y0);
  range.iterationBegin = static_cast<std::uint32_t>(x0 - g.x0) / kIterationPixels;
  range.iterationEnd = ceilDiv(static_cast<std::uint32_t>(x1 - g.x0), kIterationPixels);
  return range;
}

template <class B>
struct DecalConstants {
  using f4 = typename B::f4;
  using u4 = typename B::u4;
  DecalConstants(B& b, std::span<const std::byte> record, bool onSelf) : k(b) {
    auto splat = [&](std::size_t offset, int lane) {
      return b.splatLane(b.loadF4(record, offset), lane);
    };
    for (int r = 0; r < 3; ++r) {
      const std::size_t row = offsetof(DecalEvalRecord, decalFromCamera) + 16 * r;
      m0[r] = splat(row, 0);
      m1[r] = splat(row, 1);
      m2[r] = splat(row, 2);
      t[r] = splat(row, 3);
      normal[r] = splat(offsetof(DecalEvalRecord, planeNormal), r);
    }
    for (int a = 0; a < 2; ++a) {
      scale[a] = splat(offsetof(DecalEvalRecord, texelScale), a);
      texMax[a] = splat(offsetof(DecalEvalRecord, texelMax), a);
    }
    static_assert(offsetof(DecalEvalRecord, blockPitch) == 112);
    const auto words = b.loadU4(record, offsetof(DecalEvalRecord, blockPitch));
    selfFirst = b.splatLane(words, 1);
    selfLast = b.splatLane(words, 2);
    receiveSelf = b.splats(onSelf ? 0xffffffffu : 0u);
    notReceiver = b.splats(kNotReceiverDepth);
    below = b.splats(-kBelow);
    inverseSnormMax = b.splats(1.0f / kSnorm16Max);
    fourF = b.splats(4.0f);
    three = b.splats(3.0f);
    low8 = b.splats(0xffu);
    for (int c = 0; c < 2; ++c) {
      std::array<std::uint32_t, 4> words4{};
      for (std::uint32_t lane = 0; lane < 4; ++lane) {
        const std::uint32_t byte = 8 * c + 2 * lane;
        words4[lane] = byte | (byte + 1) << 8 | 0x80u << 16 | 0x80u << 24;
      }
      classPattern[c] = b.constU4(words4);
    }
    pixelOffsets = b.constF4(0, 1, 2, 3);
  }
  MathConstants<B> k;
  f4 m0[3], m1[3], m2[3], t[3], normal[3], scale[2], texMax[2];
  u4 selfFirst, selfLast, receiveSelf, low8, classPattern[2];
  f4 notReceiver, below, inverseSnormMax, fourF, three, pixelOffsets;
};

// A receiver in decal space: clamped texel coordinates, the height w, and whether the decal
// covers it (in its region, and not its own object unless decals fall on it).
template <class B>
struct DecalPoint {
  typename B::f4 g[2], lower[2], upper[2], w;
  typename B::u4 live;
};

template <class B>
DecalPoint<B> decalPoint(B& b, const DecalConstants<B>& c, const TileView& t, std::uint32_t row,
                         std::uint32_t group, const typename B::f4 rowB[3],
                         const typename B::f4& rx) {
  const auto& k = c.k;
  DecalPoint<B> p;
  const auto depth = b.loadF4(t.depth, std::size_t{row} * t.inputStride + 16 * std::size_t{group});
  const std::uint32_t classByte = t.idLead + 8 * group;
  const auto classWords = b.loadU4(t.ids, std::size_t{row} * t.idStride + classByte / 16 * 16);
  const auto classes = b.shuffle(classWords, classWords, c.classPattern[(classByte % 16) / 8]);
  const auto receiver = b.cmpgt(c.notReceiver, depth);
  const auto d = b.sel(k.zero, depth, receiver);
  typename B::f4 q[3];
  for (int i = 0; i < 3; ++i) q[i] = b.madd(d, b.madd(c.m0[i], rx, rowB[i]), c.t[i]);
  auto outside = b.bitOr(b.cmpgt(k.zero, q[0]), b.cmpgt(q[0], k.one));
  outside = b.bitOr(outside, b.bitOr(b.cmpgt(k.zero, q[1]), b.cmpgt(q[1], k.one)));
  outside = b.bitOr(outside, b.bitOr(b.cmpgt(c.below, q[2]), b.cmpgt(q[2], k.one)));
  const auto self = b.nor(b.cmpgt(c.selfFirst, classes), b.cmpgt(classes, c.selfLast));
  const auto excluded = b.andc(self, c.receiveSelf);
  p.live = b.andc(b.andc(receiver, outside), excluded);
  for (int a = 0; a < 2; ++a) {
    p.g[a] = clamp(b, b.msub(q[a], c.scale[a], k.half), k.zero, c.texMax[a]);
    p.lower[a] = b.convtf(b.convts(p.g[a]));  // floor: g >= 0
    p.upper[a] = b.min(b.add(p.lower[a], k.one), c.texMax[a]);
  }
  p.w = q[2];
  return p;
}

template <class B>
void rowSetUp(B& b, const DecalConstants<B>& c, const TileView& t, std::uint32_t row,
              typename B::f4 rowB[3]) {
  const auto ry = b.splats((t.y0 + static_cast<float>(row)) * t.rayScaleY + t.rayBiasY);
  for (int i = 0; i < 3; ++i) rowB[i] = b.msub(c.m1[i], ry, c.m2[i]);
  b.scalarOp(Pipe::Even, 2);
  b.branch(true);
}

template <class B>
float reduce(B& b, typename B::f4 v, bool wantMax) {
  for (auto pattern : {wordShufflePattern(2, 3, 0, 1), wordShufflePattern(1, 0, 3, 2)}) {
    const auto s = b.shuffle(v, v, b.constU4(pattern));
    v = wantMax ? b.max(v, s) : b.min(v, s);
  }
  return b.extract(v, 0);
}

struct TexelWindow {
  bool any = false;
  std::uint32_t x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // texels, inclusive
};

// The texels the receivers the decal covers reach (both bilinear corners).
template <class B>
TexelWindow touchedTexels(B& b, const DecalConstants<B>& c, const TileView& t,
                          const PassRange& range) {
  const auto& k = c.k;
  const auto big = b.splats(1e9f), none = b.splats(-1.0f);
  typename B::f4 lo[2] = {big, big}, hi[2] = {none, none};
  const auto rayScaleX = b.splats(t.rayScaleX), rayBiasX = b.splats(t.rayBiasX),
             step = b.splats(4.0f);
  for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
    typename B::f4 rowB[3];
    rowSetUp(b, c, t, r, rowB);
    auto px = b.add(b.splats(t.x0 + static_cast<float>(range.iterationBegin * kIterationPixels)),
                    c.pixelOffsets);
    for (std::uint32_t j = range.iterationBegin * 4; j < range.iterationEnd * 4; ++j) {
      const auto rx = b.madd(px, rayScaleX, rayBiasX);
      px = b.add(px, step);
      const DecalPoint<B> p = decalPoint(b, c, t, r, j, rowB, rx);
      for (int a = 0; a < 2; ++a) {
        lo[a] = b.min(lo[a], b.sel(big, p.lower[a], p.live));
        hi[a] = b.max(hi[a], b.sel(none, p.upper[a], p.live));
      }
      b.scalarOp(Pipe::Even, 2);
      b.branch(true);
    }
  }
  (void)k;
  TexelWindow w;
  const float x1 = reduce(b, hi[0], true);
  b.branch(false, x1 < 0);
  if (x1 < 0) return w;
  w.any = true;
  w.x0 = static_cast<std::uint32_t>(reduce(b, lo[0], false));
  w.y0 = static_cast<std::uint32_t>(reduce(b, lo[1], false));
  w.x1 = static_cast<std::uint32_t>(x1);
  w.y1 = static_cast<std::uint32_t>(reduce(b, hi[1], true));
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
template <class B>
void evaluateDecal(B& b, const DecalConstants<B>& c, const TileView& t, const PassRange& range,
                   std::span<const std::byte> texels, const DecalWindow& win) {
  const std::uint32_t ox = win.x0, oy = win.y0, width = win.width(), height = win.height();
  const auto ownX0 = b.splats(static_cast<float>(win.ownX0)),
             ownX1 = b.splats(static_cast<float>(win.ownX1));
  const auto ownY0 = b.splats(static_cast<float>(win.ownY0)),
             ownY1 = b.splats(static_cast<float>(win.ownY1));
  const auto& k = c.k;
  const auto rayScaleX = b.splats(t.rayScaleX), rayBiasX = b.splats(t.rayBiasX),
             step = b.splats(4.0f);
  const auto wx0 = b.splats(static_cast<float>(ox)),
             wx1 = b.splats(static_cast<float>(ox + width - 1));
  const auto wy0 = b.splats(static_cast<float>(oy)),
             wy1 = b.splats(static_cast<float>(oy + height - 1));
  const auto rowBytes = b.splats(4.0f * width);
  const auto originBias = b.splats(-(4.0f * width * oy + 4.0f * ox));
  const auto inverse255 = b.splats(1.0f / 255.0f);
  for (std::uint32_t r = range.rowBegin; r < range.rowEnd; ++r) {
    typename B::f4 rowB[3];
    rowSetUp(b, c, t, r, rowB);
    auto px = b.add(b.splats(t.x0 + static_cast<float>(range.iterationBegin * kIterationPixels)),
                    c.pixelOffsets);
    for (std::uint32_t j = range.iterationBegin * 4; j < range.iterationEnd * 4; ++j) {
      const auto rx = b.madd(px, rayScaleX, rayBiasX);
      px = b.add(px, step);
      const DecalPoint<B> p = decalPoint(b, c, t, r, j, rowB, rx);
      // A lane belongs to the window that owns its lower bilinear corner.
      const auto owned = b.nor(b.bitOr(b.cmpgt(ownX0, p.lower[0]), b.cmpgt(p.lower[0], ownX1)),
                               b.bitOr(b.cmpgt(ownY0, p.lower[1]), b.cmpgt(p.lower[1], ownY1)));
      const auto live = b.bitAnd(p.live, owned);
      // Lanes the decal does not cover are clamped into the window so that their loads stay in it.
      const auto x0 = clamp(b, p.lower[0], wx0, wx1), x1 = clamp(b, p.upper[0], wx0, wx1);
      const auto y0 = clamp(b, p.lower[1], wy0, wy1), y1 = clamp(b, p.upper[1], wy0, wy1);
      const auto fx = b.sub(p.g[0], p.lower[0]), fy = b.sub(p.g[1], p.lower[1]);
      const auto row0 = b.madd(y0, rowBytes, originBias), row1 = b.madd(y1, rowBytes, originBias);
      const auto col0 = b.mul(x0, c.fourF), col1 = b.mul(x1, c.fourF);
      const std::array<typename B::u4, 4> offsets = {
          b.asU4(b.convts(b.add(row0, col0))), b.asU4(b.convts(b.add(row0, col1))),
          b.asU4(b.convts(b.add(row1, col0))), b.asU4(b.convts(b.add(row1, col1)))};
      std::array<typename B::u4, 4> texel;
      for (int n = 0; n < 4; ++n) texel[n] = b.gather4(texels, offsets[n]);
      // Bilinear per layer, in byte units.
      typename B::f4 layer[4];
      for (int l = 0; l < 4; ++l) {
        const unsigned shift = 8 * kLayerChannel[l];
        typename B::f4 v[4];
        for (int n = 0; n < 4; ++n) v[n] = b.convtf(b.bitAnd(b.sr(texel[n], shift), c.low8));
        const auto top = b.madd(fx, b.sub(v[1], v[0]), v[0]);
        const auto bottom = b.madd(fx, b.sub(v[3], v[2]), v[2]);
        layer[l] = b.madd(fy, b.sub(bottom, top), top);
      }
      // layerOcclusion: linear between the layers at w = k / 4 and 0 at w = 1; below the
      // plane the plane layer fades to 0 over kDecalBelow.
      const auto x = b.mul(p.w, c.fourF);
      const auto kf = b.min(b.convtf(b.convts(b.max(x, k.zero))), c.three);
      const auto f = b.sub(x, kf);
      const auto k1 = b.cmpgt(kf, k.half), k2 = b.cmpgt(kf, b.splats(1.5f)),
                 k3 = b.cmpgt(kf, b.splats(2.5f));
      const auto lower = b.sel(b.sel(b.sel(layer[0], layer[1], k1), layer[2], k2), layer[3], k3);
      const auto upper = b.sel(b.sel(b.sel(layer[1], layer[2], k1), layer[3], k2), k.zero, k3);
      const auto above = b.madd(f, b.sub(upper, lower), lower);
      const auto under = b.mul(layer[0], b.madd(p.w, c.fourF, k.one));
      const auto occlusionBytes = b.sel(above, under, b.cmpgt(k.zero, p.w));
      // The receiver's normal (decodeOctahedral, normal_packing.h) against the plane's.
      const std::size_t at = std::size_t{r} * t.inputStride + 16 * std::size_t{j};
      const auto packed = b.asI4(b.loadU4(t.normal, at));
      auto nx = b.mul(b.convtf(b.sr(b.sl(packed, 16), 16)), c.inverseSnormMax);
      auto ny = b.mul(b.convtf(b.sr(packed, 16)), c.inverseSnormMax);
      const auto nz = b.sub(b.sub(k.one, absolute(b, k, nx)), absolute(b, k, ny));
      const auto fold = b.max(b.sub(k.zero, nz), k.zero);
      nx = b.sub(nx, b.asF4(b.bitOr(b.asU4(fold), b.bitAnd(b.asU4(nx), k.sign))));
      ny = b.sub(ny, b.asF4(b.bitOr(b.asU4(fold), b.bitAnd(b.asU4(ny), k.sign))));
      const auto length2 = b.madd(nx, nx, b.madd(ny, ny, b.mul(nz, nz)));
      const auto dot = b.madd(nx, c.normal[0], b.madd(ny, c.normal[1], b.mul(nz, c.normal[2])));
      const auto cosine =
          clamp(b, b.mul(dot, reciprocalSqrt(b, k, b.max(length2, k.tiny))), k.minusOne, k.one);
      const auto facing = b.madd(cosine, k.half, k.half);
      const auto o = clamp(b, b.mul(b.mul(occlusionBytes, inverse255), facing), k.zero, k.one);
      const std::size_t accAt = std::size_t{r} * t.accStride + kAccLeadBytes + 16 * std::size_t{j};
      const auto acc = b.loadF4(t.acc, accAt);
      b.store(t.acc, accAt, b.nmsub(acc, b.sel(k.zero, o, live), acc));
      b.scalarOp(Pipe::Even, 2);
      b.branch(true);
    }
  }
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
      survivors.push_back({e, range});
    }
  });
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
    std::optional<DecalConstants<CountingMachine>> constants;
    TexelWindow touched;
    computeSegment(b, mfc, name + ": touched texels", [&] {
      constants.emplace(b, record, decals.onSelf);
      touched = touchedTexels(b, *constants, view, survivors[s].range);
    });
    if (!touched.any) continue;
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
        evaluateDecal(b, *constants, view, survivors[s].range, ls.span<const std::byte>(texels), w);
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
