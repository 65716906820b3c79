#include "spu_sim/kernel_costs.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "spu_sim/decal_kernels.h"
#include "spu_sim/dxt5_decode.h"
#include "spu_sim/local_store.h"

namespace aof::spu {
namespace {

using Counted = Unrolled<CountingMachine, kUnroll>;

// A tile of 2 rows by 3 iterations with a 2 x 2 x 2 field covering it: the loops' timing
// does not depend on the values, only on the loop counts.
class CalibrationTile {
 public:
  static constexpr std::uint32_t kRows = 2 * kUnroll, kIterations = 3;

  CalibrationTile() : ls_(LocalStoreConfig{kDefaultLocalStoreBytes, 0}) {
    view_.rows = kRows;
    view_.iterations = kIterations;
    view_.inputStride = kIterations * kIterationBytes;
    view_.idStride = kIterations * kIterationClassBytes + 16;
    view_.aoQuadwords = kIterations;
    view_.aoStride = kIterations * 16;
    view_.accStride =
        std::max(kAccLeadBytes + kIterations * kIterationBytes, (4 * kIterations + 3) * 16);
    view_.rayScaleX = 0.01f;
    view_.rayBiasX = -0.5f;
    view_.rayScaleY = -0.01f;
    view_.rayBiasY = 0.5f;
    const LsBuffer depth = ls_.allocate("depth", kRows * view_.inputStride, 128);
    for (float& d : ls_.span<float>(depth)) d = 1.0f;
    view_.depth = ls_.span<const std::byte>(depth);
    const LsBuffer background = ls_.allocate("background", kRows * view_.inputStride, 128);
    for (float& d : ls_.span<float>(background)) d = std::numeric_limits<float>::infinity();
    background_ = ls_.span<const std::byte>(background);
    view_.normal =
        ls_.span<const std::byte>(ls_.allocate("normals", kRows * view_.inputStride, 128));
    view_.ids = ls_.span<const std::byte>(ls_.allocate("classes", kRows * view_.idStride, 128));
    view_.acc = ls_.span<std::byte>(ls_.allocate("acc", kRows * view_.accStride, 128));
    view_.ao = ls_.span<std::byte>(ls_.allocate("ao", kRows * view_.aoStride, 128));

    FieldEvalRecord f{};
    for (int r = 0; r < 3; ++r) {
      f.objectFromCamera[r][r] = 1.0f;
      f.boxMin[r] = -1e6f;
      f.boxMax[r] = 1e6f;
      f.gridScale[r] = 1.0f;
      f.gridMax[r] = 1.0f;
      f.normalToVoxel[r][r] = 1.0f;
      f.axisToWorld[r][r] = 1.0f;
      f.res[r] = 2;
    }
    f.rowPitch = 16;
    f.slicePitch = 32;
    f.textureBytes = 64;
    const LsBuffer record = ls_.allocate("record", sizeof f, 128);
    std::memcpy(ls_.span<std::byte>(record).data(), &f, sizeof f);
    record_ = ls_.span<const std::byte>(record);
    texture_ = ls_.span<const std::byte>(ls_.allocate("texture", f.textureBytes, 128));
    window_.y1 = window_.ownY1 = window_.z1 = window_.ownZ1 = 1;
    window_.sliceBytes = f.slicePitch;

    FieldCullRecord hit{}, miss{};
    for (int c = 0; c < 8; ++c) {
      hit.cornerX[c] = (c & 1) ? 1.0f : -1.0f;
      hit.cornerY[c] = (c & 2) ? 1.0f : -1.0f;
      hit.cornerZ[c] = (c & 4) ? -2.0f : -4.0f;
      miss.cornerX[c] = hit.cornerX[c] + 100.0f;
      miss.cornerY[c] = hit.cornerY[c];
      miss.cornerZ[c] = hit.cornerZ[c];
    }
    const LsBuffer cull = ls_.allocate("cull", 2 * sizeof(FieldCullRecord), 128);
    std::memcpy(ls_.span<std::byte>(cull).data(), &hit, sizeof hit);
    std::memcpy(ls_.span<std::byte>(cull).data() + sizeof hit, &miss, sizeof miss);
    hitRecord_ = ls_.span<const std::byte>(cull).first(sizeof hit);
    missRecord_ = ls_.span<const std::byte>(cull).subspan(sizeof hit);
    frustum_ = {-0.5f, 0.5f, -0.5f, 0.5f, 2.5f, 3.5f};
    blockBounds_ = ls_.span<std::byte>(ls_.allocate("block bounds", 16 * kIterations, 128));
    const LsBuffer blockDepth = ls_.allocate("one block's bounds", 16, 16);
    ls_.span<float>(blockDepth)[0] = 1.0f;  // depth range [1, 10]: the hit record's box is in it
    ls_.span<float>(blockDepth)[1] = 10.0f;
    frustumInputs_.bounds = ls_.span<const std::byte>(blockDepth);
    frustumInputs_.x0 = 16;
    frustumInputs_.x1 = 31;
    frustumInputs_.y0 = 8;
    frustumInputs_.y1 = 15;
    frustumInputs_.rayScaleX = view_.rayScaleX;
    frustumInputs_.rayBiasX = view_.rayBiasX;
    frustumInputs_.rayScaleY = view_.rayScaleY;
    frustumInputs_.rayBiasY = view_.rayBiasY;

    // A decal covering every receiver at the middle of an 8 x 8 texel window (q = t).
    DecalEvalRecord d{};
    for (int r = 0; r < 3; ++r) d.decalFromCamera[r][3] = 0.5f;
    d.planeNormal[2] = 1.0f;
    for (int a = 0; a < 2; ++a) {
      d.texelScale[a] = 8.0f;
      d.texelMax[a] = 7.0f;
      d.res[a] = 8;
    }
    d.blocksX = d.blocksY = 2;
    d.blockPitch = 32;
    d.selfFirst = 1;  // no class: the tile's classes are 0
    d.selfLast = 0;
    const LsBuffer decal = ls_.allocate("decal record", sizeof d, 128);
    std::memcpy(ls_.span<std::byte>(decal).data(), &d, sizeof d);
    decalRecord_ = ls_.span<const std::byte>(decal);
    decalTexels_ =
        ls_.span<const std::byte>(ls_.allocate("decal texels", 8 * 8 * kDxt5TexelBytes, 128));
    decalWindow_.x1 = decalWindow_.ownX1 = decalWindow_.y1 = decalWindow_.ownY1 = 7;
    // Receivers everywhere but in iteration 1 of each row.
    const LsBuffer gap = ls_.allocate("depth with a gap", kRows * view_.inputStride, 128);
    const std::span<float> gapDepth = ls_.span<float>(gap);
    for (std::size_t i = 0; i < gapDepth.size(); ++i)
      gapDepth[i] = (i * 4 / kIterationBytes) % kIterations == 1
                        ? std::numeric_limits<float>::infinity()
                        : 1.0f;
    gap_ = ls_.span<const std::byte>(gap);
  }

  enum class Receivers { All, None, AllButIteration1 };
  TileView view(std::uint32_t rows, std::uint32_t iterations, bool receivers = true) const {
    return view(rows, iterations, receivers ? Receivers::All : Receivers::None);
  }
  TileView view(std::uint32_t rows, std::uint32_t iterations, Receivers receivers) const {
    TileView v = view_;
    if (receivers == Receivers::None) v.depth = background_;
    if (receivers == Receivers::AllButIteration1) v.depth = gap_;
    v.rows = rows;
    v.iterations = iterations;
    v.aoQuadwords = iterations;
    return v;
  }
  PassRange range(std::uint32_t rows, std::uint32_t iterations) const {
    return {0, rows, 0, iterations};
  }

  LocalStore ls_;
  TileView view_;
  std::span<const std::byte> background_, gap_, record_, texture_, hitRecord_, missRecord_;
  std::span<const std::byte> decalRecord_, decalTexels_;
  DecalWindow decalWindow_;
  std::span<std::byte> blockBounds_;
  BlockFrustumInputs frustumInputs_;
  TextureWindow window_;
  TileFrustum frustum_;
};

template <class Run>
std::uint64_t cyclesOf(const SimdTimingTable& timing, Run&& run) {
  CountingMachine counting(timing);
  Counted m(counting);
  run(m);
  return counting.counts().drainedCycles;
}

// c(rows, iterations) = fixed + rows * (perRow + iterations * perIteration), from three runs.
template <class Cycles>
LoopCost fitCycles(Cycles&& c) {
  const std::int64_t c12 = c(1, 2), c13 = c(1, 3), c23 = c(2, 3);
  LoopCost cost;
  cost.perIteration = c13 - c12;
  cost.perRow = c23 - c13 - 3 * cost.perIteration;
  cost.fixed = c13 - cost.perRow - 3 * cost.perIteration;
  return cost;
}
template <class Run>
LoopCost fit(const SimdTimingTable& timing, Run&& run) {
  return fitCycles([&](std::uint32_t rows, std::uint32_t iterations) {
    return static_cast<std::int64_t>(
        cyclesOf(timing, [&](Counted& m) { run(m, rows, iterations); }));
  });
}

// As computeSegment counts a segment: from a drained pipeline, after `setUp` (whose values the
// segment uses, made earlier in the job).
template <class SetUp, class Run>
std::int64_t segmentCycles(const SimdTimingTable& timing, SetUp&& setUp, Run&& run) {
  CountingMachine counting(timing);
  Counted m(counting);
  auto state = setUp(m);
  counting.drainPipeline();
  const std::uint64_t before = counting.counts().drainedCycles;
  run(m, state);
  return static_cast<std::int64_t>(counting.counts().drainedCycles - before);
}

DecalCosts calibrateDecals(const CalibrationTile& t, const SimdTimingTable& timing) {
  using Receivers = CalibrationTile::Receivers;
  DecalCosts d;
  // Touched texels, constants included: c(rows, iterations) = fixed + rows * (perRow +
  // iterations * perIteration) + iterations * coveredBlock over one range, from four runs.
  auto touched = [&](std::span<const PassRange> ranges, Receivers receivers) {
    return static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) {
      const TileView v = t.view(CalibrationTile::kRows, CalibrationTile::kIterations, receivers);
      const DecalConstants<Counted> c(m, t.decalRecord_, false, v.idLead);
      touchedTexels(m, c, v, ranges);
    }));
  };
  auto one = [&](std::uint32_t rows, std::uint32_t iterations,
                 Receivers receivers = Receivers::All) {
    const PassRange r = t.range(rows, iterations);
    return touched(std::span(&r, 1), receivers);
  };
  const std::int64_t c12 = one(1, 2), c13 = one(1, 3), c22 = one(2, 2), c23 = one(2, 3);
  d.touched.perIteration = (c23 - c22) - (c13 - c12);
  d.coveredBlock = (c13 - c12) - d.touched.perIteration;
  d.touched.perRow = c23 - c13 - 3 * d.touched.perIteration;
  d.touched.fixed = c13 - d.touched.perRow - 3 * d.touched.perIteration - 3 * d.coveredBlock;
  d.uncoveredBlock = d.coveredBlock + one(1, 3, Receivers::AllButIteration1) - c13;
  d.untouched = one(1, 3, Receivers::None) - (c13 - 3 * d.coveredBlock + 3 * d.uncoveredBlock);
  {
    const PassRange two[2] = {t.range(1, 3), t.range(1, 3)};
    d.touchedRange = touched(std::span(two), Receivers::All) - c13 -
                     (d.touched.perRow + 3 * d.touched.perIteration + 3 * d.coveredBlock);
  }
  // Evaluate over one window, the constants made before (in the touched-texels segment).
  auto evaluate = [&](std::span<const PassRange> ranges) {
    const TileView v = t.view(CalibrationTile::kRows, CalibrationTile::kIterations);
    return segmentCycles(
        timing,
        [&](Counted& m) { return DecalConstants<Counted>(m, t.decalRecord_, false, v.idLead); },
        [&](Counted& m, const DecalConstants<Counted>& c) {
          evaluateDecal(m, c, v, ranges, t.decalTexels_, t.decalWindow_);
        });
  };
  d.evaluate = fitCycles([&](std::uint32_t rows, std::uint32_t iterations) {
    const PassRange r = t.range(rows, iterations);
    return evaluate(std::span(&r, 1));
  });
  {
    const PassRange two[2] = {t.range(1, 3), t.range(1, 3)};
    d.evaluateRange = evaluate(std::span(two)) -
                      static_cast<std::int64_t>(d.evaluate.cycles(1, 3)) - d.evaluate.perRow -
                      3 * d.evaluate.perIteration;
  }
  d.decode = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t blocks) {
    chargeDxt5Decode(m.base(), rows * blocks);
  });
  return d;
}

}  // namespace

KernelCosts KernelCosts::calibrate(Occlusion model, const SimdTimingTable& timing) {
  CalibrationTile t;
  FieldPassSettings settings;
  settings.model = model;
  settings.normalOffset = 0.5f;
  KernelCosts k;
  k.model = model;
  k.depthBounds = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t iterations) {
    depthBoundsPass(m, t.view(rows, iterations));
  });
  k.touchedVoxels = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t iterations) {
    touchedVoxelsPass(m, t.view(rows, iterations), t.record_, t.range(rows, iterations), settings);
  });
  k.evaluate = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t iterations) {
    const PassRange range = t.range(rows, iterations);
    evaluateFieldPass(m, t.view(rows, iterations), t.record_, t.texture_, t.window_,
                      std::span(&range, 1), settings);
  });
  {
    const PassRange two[2] = {t.range(1, 3), t.range(1, 3)};
    const std::int64_t c2 = static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) {
      evaluateFieldPass(m, t.view(1, 3), t.record_, t.texture_, t.window_, std::span(two),
                        settings);
    }));
    k.evaluateRange = c2 - static_cast<std::int64_t>(k.evaluate.cycles(1, 3)) - k.evaluate.perRow -
                      3 * k.evaluate.perIteration;
  }
  k.blockBounds = fit(timing, [&](Counted& m, std::uint32_t blocks, std::uint32_t rowsInBlock) {
    blockBoundsPass(m, t.view(rowsInBlock, 3), t.blockBounds_, 0, 1, 0, blocks);
  });
  k.pack = fit(timing, [&](Counted& m, std::uint32_t rowGroups, std::uint32_t iterations) {
    packPass(m, t.view(rowGroups * kUnroll, iterations));  // kUnroll rows an iteration
  });
  k.fill = fit(timing, [&](Counted& m, std::uint32_t rowGroups, std::uint32_t iterations) {
    fillPass(m, t.view(rowGroups * kUnroll, iterations));
  });
  const auto emptyMinusFull = [&](auto&& run) {
    const auto c = [&](bool receivers) {
      return static_cast<std::int64_t>(
          cyclesOf(timing, [&](Counted& m) { run(m, t.view(1, 3, receivers)); }));
    };
    return c(false) - c(true);
  };
  k.emptyTile = emptyMinusFull([&](Counted& m, const TileView& v) { depthBoundsPass(m, v); });
  k.untouchedField = emptyMinusFull([&](Counted& m, const TileView& v) {
    touchedVoxelsPass(m, v, t.record_, t.range(1, 3), settings);
  });
  // An entry of each decision from a drained pipeline, and after a hit.
  auto cullCosts = [&](auto&& entry) {
    CullCosts c;
    const std::int64_t hit =
        static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) { entry(m, Cull::Hit); }));
    for (Cull d : {Cull::Outside, Cull::Missed, Cull::Hit}) {
      const auto k = static_cast<std::size_t>(d);
      c.first[k] = static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) { entry(m, d); }));
      c.afterHit[k] = static_cast<std::int64_t>(cyclesOf(timing,
                                                         [&](Counted& m) {
                                                           entry(m, Cull::Hit);
                                                           entry(m, d);
                                                         })) -
                      hit;
    }
    return c;
  };
  auto recordFor = [&](Cull d) { return d == Cull::Hit ? t.hitRecord_ : t.missRecord_; };
  k.tileCull = cullCosts(
      [&](Counted& m, Cull d) { cullEntry(m, d == Cull::Outside, recordFor(d), t.frustum_); });
  k.blockCull = cullCosts([&](Counted& m, Cull d) {
    cullBlock(m, d == Cull::Outside, t.frustumInputs_, recordFor(d));
  });
  k.decal = calibrateDecals(t, timing);
  return k;
}

}  // namespace aof::spu
