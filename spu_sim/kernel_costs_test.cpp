// The per-loop cost model (kernel_costs.h) against the CountingMachine on what the model does
// not see at calibration: random sequences of cull decisions, and the decal passes over random
// runs of culling blocks with random coverage. The model must give the counted cycles exactly.
#include "spu_sim/kernel_costs.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "spu_sim/decal_kernels.h"
#include "spu_sim/dxt5_decode.h"
#include "spu_sim/local_store.h"
#include "spu_sim/unrolled_machine.h"

namespace aof::spu {
namespace {

using Counted = Unrolled<CountingMachine, kUnroll>;

// Counted as computeSegment counts a segment: from a drained pipeline.
template <class Run>
std::uint64_t segmentCycles(CountingMachine& counting, Run&& run) {
  counting.drainPipeline();
  const std::uint64_t before = counting.counts().drainedCycles;
  run();
  return counting.counts().drainedCycles - before;
}

FieldCullRecord boxAt(float x) {  // a 2 x 2 x 2 box at depth 2..4, centred on (x, 0)
  FieldCullRecord r{};
  for (int c = 0; c < 8; ++c) {
    r.cornerX[c] = x + ((c & 1) ? 1.0f : -1.0f);
    r.cornerY[c] = (c & 2) ? 1.0f : -1.0f;
    r.cornerZ[c] = (c & 4) ? -2.0f : -4.0f;
  }
  return r;
}

TEST(KernelCosts, RandomCullSequencesCostWhatTheyCount) {
  const KernelCosts k = KernelCosts::calibrate(Occlusion::Cap);
  const FieldCullRecord records[2] = {boxAt(0.0f), boxAt(100.0f)};  // hit, miss
  const auto bytes = std::as_bytes(std::span(records));
  const TileFrustum frustum{-0.5f, 0.5f, -0.5f, 0.5f, 2.5f, 3.5f};
  const float blockDepth[4] = {1.0f, 10.0f, 0.0f, 0.0f};
  BlockFrustumInputs in;
  in.bounds = std::as_bytes(std::span(blockDepth));
  in.x0 = 16;
  in.x1 = 31;
  in.y0 = 8;
  in.y1 = 15;
  in.rayScaleX = 0.01f;
  in.rayBiasX = -0.5f;
  in.rayScaleY = -0.01f;
  in.rayBiasY = 0.5f;
  std::mt19937 random(9);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 17;
    for (bool blocks : {false, true}) {
      CountingMachine counting;
      Counted m(counting);
      CullTally tally;
      std::array<std::uint64_t, 3> seen{};
      const std::uint64_t counted = segmentCycles(counting, [&] {
        for (int e = 0; e < n; ++e) {
          const int pick = static_cast<int>(random() % 3);  // outside, missed, hit
          const auto record =
              bytes.subspan(pick == 2 ? 0 : sizeof(FieldCullRecord), sizeof(FieldCullRecord));
          const Cull c = tally.add(blocks ? cullBlock(m, pick == 0, in, record)
                                          : cullEntry(m, pick == 0, record, frustum));
          ASSERT_EQ(static_cast<int>(c), pick);
          ++seen[static_cast<std::size_t>(c)];
        }
      });
      EXPECT_EQ((blocks ? k.blockCull : k.tileCull).cycles(tally), counted) << "trial " << trial;
      for (std::size_t d = 0; d < 3; ++d) EXPECT_EQ(tally.decisions[d], seen[d]);
    }
  }
}

// A tile of 24 rows by 4 iterations in a local store, with a decal covering every receiver.
class DecalTile {
 public:
  static constexpr std::uint32_t kRows = 24, kIterations = 4;

  DecalTile() : ls_(LocalStoreConfig{kDefaultLocalStoreBytes, 0}) {
    view_.rows = kRows;
    view_.iterations = kIterations;
    view_.inputStride = kIterations * kIterationBytes;
    view_.idStride = kIterations * kIterationClassBytes + 16;
    view_.accStride = kAccLeadBytes + kIterations * kIterationBytes;
    view_.x0 = 32;
    view_.y0 = 16;
    view_.rayScaleX = 0.01f;
    view_.rayBiasX = -0.5f;
    view_.rayScaleY = -0.01f;
    view_.rayBiasY = 0.5f;
    depth_ = ls_.allocate("depth", kRows * view_.inputStride, 128);
    view_.depth = ls_.span<const std::byte>(depth_);
    view_.normal =
        ls_.span<const std::byte>(ls_.allocate("normals", kRows * view_.inputStride, 128));
    view_.ids = ls_.span<const std::byte>(ls_.allocate("classes", kRows * view_.idStride, 128));
    view_.acc = ls_.span<std::byte>(ls_.allocate("acc", kRows * view_.accStride, 128));
    DecalEvalRecord d{};
    for (int r = 0; r < 3; ++r) d.decalFromCamera[r][3] = 0.5f;
    d.planeNormal[2] = 1.0f;
    for (int a = 0; a < 2; ++a) {
      d.texelScale[a] = 8.0f;
      d.texelMax[a] = 7.0f;
    }
    d.selfFirst = 1;
    d.selfLast = 0;
    const LsBuffer record = ls_.allocate("record", sizeof d, 128);
    std::memcpy(ls_.span<std::byte>(record).data(), &d, sizeof d);
    record_ = ls_.span<const std::byte>(record);
    texels_ = ls_.span<const std::byte>(ls_.allocate("texels", 8 * 8 * 4, 128));
    window_.x1 = window_.ownX1 = window_.y1 = window_.ownY1 = 7;
  }

  // Receivers (depth 1) in the pixels of block (row / 8, iteration) where covered(...) holds.
  template <class Covered>
  void setReceivers(Covered&& covered) {
    const std::span<float> d = ls_.span<float>(depth_);
    for (std::uint32_t r = 0; r < kRows; ++r)
      for (std::uint32_t p = 0; p < kIterations * kIterationPixels; ++p)
        d[r * kIterations * kIterationPixels + p] = covered(r / kBlockRows, p / kIterationPixels)
                                                        ? 1.0f
                                                        : std::numeric_limits<float>::infinity();
  }

  LocalStore ls_;
  LsBuffer depth_;
  TileView view_;
  std::span<const std::byte> record_, texels_;
  DecalWindow window_;
};

TEST(KernelCosts, TheDecalPassesOverRandomBlocksCostWhatTheyCount) {
  const KernelCosts k = KernelCosts::calibrate(Occlusion::Cap);
  DecalTile t;
  std::mt19937 random(4);
  std::size_t withCoverage = 0, without = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const std::uint32_t mask = trial % 10 == 0 ? 0u : static_cast<std::uint32_t>(random());
    t.setReceivers([&](std::uint32_t br, std::uint32_t i) { return (mask >> (br * 4 + i)) & 1; });
    // Runs of blocks as the per-block cull makes them: per block row, runs of iterations,
    // the rows clipped to the decal's rectangle.
    const std::uint32_t rowBegin = random() % 8, rowEnd = 16 + random() % 9;
    std::vector<PassRange> ranges;
    for (std::uint32_t br = rowBegin / kBlockRows; br * kBlockRows < rowEnd; ++br)
      for (std::uint32_t i = 0; i < DecalTile::kIterations; ++i) {
        if (random() % 3 == 0) continue;
        const std::uint32_t r0 = std::max(rowBegin, br * kBlockRows),
                            r1 = std::min(rowEnd, (br + 1) * kBlockRows);
        if (!ranges.empty() && ranges.back().rowBegin == r0 && ranges.back().iterationEnd == i)
          ++ranges.back().iterationEnd;
        else
          ranges.push_back({r0, r1, i, i + 1});
      }
    if (ranges.empty()) continue;
    CountingMachine counting;
    Counted m(counting);
    std::optional<DecalConstants<Counted>> c;
    TexelWindow touched;
    const std::uint64_t touchedCycles = segmentCycles(counting, [&] {
      c.emplace(m, t.record_, false, t.view_.idLead);
      touched = touchedTexels(m, *c, t.view_, ranges);
    });
    EXPECT_EQ(k.decal.touchedCycles(ranges, touched.blocks), touchedCycles) << "trial " << trial;
    (touched.any ? withCoverage : without) += 1;
    if (!touched.any) continue;
    const std::uint64_t evaluateCycles = segmentCycles(
        counting, [&] { evaluateDecal(m, *c, t.view_, touched.blocks, t.texels_, t.window_); });
    EXPECT_EQ(k.decal.evaluateCycles(touched.blocks), evaluateCycles) << "trial " << trial;
  }
  EXPECT_GT(withCoverage, 10u);
  EXPECT_GT(without, 0u);
}

TEST(KernelCosts, Dxt5DecodeCostsWhatItCounts) {
  const KernelCosts k = KernelCosts::calibrate(Occlusion::Cap);
  for (std::uint32_t blocks : {1u, 2u, 7u, 120u}) {
    CountingMachine counting;
    const std::uint64_t counted =
        segmentCycles(counting, [&] { chargeDxt5Decode(counting, blocks); });
    EXPECT_EQ(k.decal.decode.cycles(1, blocks), counted) << blocks << " blocks";
  }
}

}  // namespace
}  // namespace aof::spu
