// The frame's timing: twice the pixels take about twice the compute, a starved bus shows as
// DMA waits, and the per-loop cycle model gives the cycles counting every job gives.
#include <gtest/gtest.h>

#include <variant>

#include "spu_sim/engine_tests/test_scenes.h"

namespace aof::spu {
namespace {

double computeCycles(const SpuFrameStats& s) {
  return s.totals().computeCycles;
}

TEST(SpuTiming, TwiceThePixelsTakeAboutTwiceTheCompute) {
  const test::BakedScene& baked = test::bakedScene("sphere_plane");
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  double cycles[2];
  // 57,600 and 114,808 pixels. (Much smaller images scale worse: a 32-pixel tile is then a
  // large part of the view, and its coarser frustum keeps the field in more tiles.)
  const int sizes[2][2] = {{320, 180}, {452, 254}};
  for (int i = 0; i < 2; ++i) {
    const GBuffer g = test::renderGBuffer(baked, "0", sizes[i][0], sizes[i][1]);
    SpuEngineOptions o;
    o.tile = 32;
    auto engine = makeSpuEngine(o);
    engine->prepare(g, fields, {});
    engine->run();
    cycles[i] = computeCycles(engine->stats());
  }
  EXPECT_GT(cycles[1] / cycles[0], 1.8);
  EXPECT_LT(cycles[1] / cycles[0], 2.2);
}

TEST(SpuTiming, AStarvedBusMakesTheFrameDmaBound) {
  const test::BakedScene& baked = test::bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  SpuEngineOptions o;
  o.tile = 8;
  auto normal = makeSpuEngine(o);
  o.timing.memoryBandwidthBytesPerSecond = 0.2e9;
  o.timing.spuBandwidthBytesPerSecond = 0.2e9;
  auto starved = makeSpuEngine(o);
  normal->prepare(g, fields, {});
  starved->prepare(g, fields, {});
  normal->run();
  starved->run();
  EXPECT_LT(normal->stats().dmaWaitShare, 0.3);
  EXPECT_GT(starved->stats().dmaWaitShare, 0.6);
  EXPECT_LT(starved->stats().utilisation, 0.3);
  EXPECT_GT(starved->stats().frameMs, 3 * normal->stats().frameMs);
  EXPECT_EQ(computeCycles(normal->stats()), computeCycles(starved->stats()));
}

TEST(SpuTiming, TheLoopModelAgreesWithCountingEveryJob) {
  const test::BakedScene& baked = test::bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  for (const auto& [tile, lsKib] :
       {std::pair{32u, 256u}, std::pair{16u, 46u}}) {  // 46 KiB: fields streamed
    SpuEngineOptions o;
    o.tile = tile;
    o.lsKib = lsKib;
    auto modelled = makeSpuEngine(o);
    o.countCycles = true;
    auto counted = makeSpuEngine(o);
    modelled->prepare(g, fields, {});
    counted->prepare(g, fields, {});
    EXPECT_EQ(modelled->run().ao, counted->run().ao);
    const auto& a = modelled->stats().jobs;
    const auto& b = counted->stats().jobs;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t j = 0; j < a.size(); ++j)
      EXPECT_EQ(a[j].computeCycles, b[j].computeCycles) << a[j].label;
    EXPECT_EQ(modelled->stats().frameMs, counted->stats().frameMs);
  }
}

// The fields' and the decals' segments alike, every compute segment of every job: the same
// cycles from the model as counted, and the same AO bytes. On the street with its decals, with
// whole decals and with decals fetched in windows (a 46 KiB store), fields streamed too.
TEST(SpuTiming, TheLoopModelGivesTheCountedCyclesOfEverySegmentWithDecals) {
  const test::BakedScene& baked = test::bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  ASSERT_FALSE(fields.decals.empty());
  for (const auto& [tile, lsKib] :
       {std::pair{32u, 256u}, std::pair{64u, 256u}, std::pair{16u, 46u}}) {
    SpuEngineOptions o;
    o.tile = tile;
    o.lsKib = lsKib;
    auto modelled = makeSpuEngine(o);
    o.countCycles = true;
    auto counted = makeSpuEngine(o);
    modelled->prepare(g, fields, {});
    counted->prepare(g, fields, {});
    EXPECT_EQ(modelled->run().ao, counted->run().ao) << "tile " << tile;
    const std::vector<JobTrace>& a = modelled->traces();
    const std::vector<JobTrace>& b = counted->traces();
    ASSERT_EQ(a.size(), b.size());
    std::size_t decalSegments = 0;
    for (std::size_t j = 0; j < a.size(); ++j) {
      std::vector<const ComputeOp*> x, y;
      for (const TraceOp& op : a[j].ops)
        if (const auto* c = std::get_if<ComputeOp>(&op.op)) x.push_back(c);
      for (const TraceOp& op : b[j].ops)
        if (const auto* c = std::get_if<ComputeOp>(&op.op)) y.push_back(c);
      ASSERT_EQ(x.size(), y.size()) << a[j].label;
      for (std::size_t k = 0; k < x.size(); ++k) {
        EXPECT_EQ(x[k]->label, y[k]->label) << a[j].label;
        EXPECT_EQ(x[k]->cycles, y[k]->cycles) << a[j].label << ": " << x[k]->label;
        decalSegments += x[k]->label.find("decal") != std::string::npos;
      }
    }
    EXPECT_GT(decalSegments, 0u) << "tile " << tile;
    EXPECT_EQ(modelled->stats().frameCycles, counted->stats().frameCycles) << "tile " << tile;
  }
}

}  // namespace
}  // namespace aof::spu
