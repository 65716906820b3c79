// Jobs over several tiles (docs/spu-engine.md, "Jobs over several tiles"): the same AO bytes
// as one tile per job, each field's record and whole texture fetched once per job, and the
// next job's input prefetched only once the last tile has begun.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <utility>

#include "spu_sim/engine_tests/test_scenes.h"

namespace aof::spu {
namespace {

using test::bakedScene;

struct SpuRun {
  AoImage ao;
  SpuFrameStats stats;
  std::vector<JobTrace> traces;
  Timeline timeline;
};

// A baked scene's G-buffer from `camera` and its runtime (RGBA8) fields.
struct Frame {
  GBuffer g;
  apply::FieldSet fields;
};
Frame frameOf(const std::string& scene, const std::string& camera, int width, int height) {
  const test::BakedScene& baked = bakedScene(scene);
  return {test::renderGBuffer(baked, camera, width, height),
          apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8)};
}

SpuRun runSpu(const GBuffer& g, const apply::FieldSet& fields, const apply::ApplySettings& s,
              SpuEngineOptions o) {
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, s);
  SpuRun r;
  r.ao = engine->run();
  r.stats = engine->stats();
  r.traces = engine->traces();
  r.timeline = engine->timeline();
  return r;
}

TEST(SpuJobTiles, SameBytesAsOneTileJobsAndWithinOneStepOfTheReference) {
  struct Case {
    const char* scene;
    const char* camera;
    int width, height;
  };
  for (const Case c : {Case{"street", "StreetView", 240, 135}, Case{"street", "Overview", 200, 113},
                       Case{"sphere_plane", "0", 240, 135}}) {
    const auto [g, fields] = frameOf(c.scene, c.camera, c.width, c.height);
    const AoImage reference = test::referenceAo(g, fields, {});
    for (std::uint32_t tile : {16u, 32u}) {
      for (bool prefetchNormals : {true, false}) {
        SpuEngineOptions o;
        o.tile = tile;
        o.prefetchNormals = prefetchNormals;
        const SpuRun single = runSpu(g, fields, {}, o);
        for (const auto& [w, h] : {std::pair{2u, 1u}, {2u, 2u}, {3u, 2u}, {16u, 16u}}) {
          for (std::uint32_t spus : {1u, 6u}) {
            o.jobTilesX = w;
            o.jobTilesY = h;
            o.spus = spus;
            const SpuRun multi = runSpu(g, fields, {}, o);
            const std::string what = std::string(c.scene) + " " + c.camera + " tile " +
                                     std::to_string(tile) + " jobs " + std::to_string(w) + "x" +
                                     std::to_string(h) + " spus " + std::to_string(spus) +
                                     (prefetchNormals ? "" : " normals on demand");
            EXPECT_EQ(multi.ao.ao, single.ao.ao) << what;
            EXPECT_EQ(multi.ao.valid, single.ao.valid) << what;
            const test::Difference d = test::difference(reference, multi.ao);
            EXPECT_EQ(d.maskMismatches, 0u) << what;
            EXPECT_LE(d.worst, 1.0 / 255) << what;
            const SpuFrameStats::Totals t = multi.stats.totals();
            EXPECT_EQ(t.tiles, single.stats.totals().tiles) << what;
            EXPECT_EQ(t.fieldPieces, single.stats.totals().fieldPieces) << what;
            EXPECT_LE(t.lsHighWater, o.lsKib * 1024) << what;
          }
        }
      }
    }
  }
}

TEST(SpuJobTiles, AJobFetchesEachRecordAndWholeTextureOnce) {
  const auto [g, fields] = frameOf("street", "StreetView", 240, 135);
  SpuEngineOptions o;
  o.tile = 16;
  const SpuRun single = runSpu(g, fields, {}, o);
  o.jobTilesX = o.jobTilesY = 4;
  const SpuRun multi = runSpu(g, fields, {}, o);
  const SpuFrameStats::Totals a = single.stats.totals(), b = multi.stats.totals();
  ASSERT_EQ(a.streamedFields, 0u);
  ASSERT_EQ(b.streamedFields, 0u);
  EXPECT_EQ(a.texturesReused, 0u);
  EXPECT_GT(b.texturesReused, 0u);
  EXPECT_GT(b.recordsReused, 0u);
  EXPECT_EQ(b.textureBytes + b.textureBytesReused, a.textureBytes);
  EXPECT_LT(b.textureBytes, a.textureBytes);
  EXPECT_LT(b.dmaBytesIn, a.dmaBytesIn);
  for (const JobTrace& trace : multi.traces) {
    std::set<Ea> textures, records;
    for (const TraceOp& op : trace.ops) {
      const auto* c = std::get_if<DmaCommandOp>(&op.op);
      if (!c) continue;
      if (c->label.ends_with(" texture")) {
        EXPECT_TRUE(textures.insert(c->ea).second) << trace.label << ": " << c->label << " again";
      }
      if (c->label == "field records") {
        for (const DmaElement& e : c->elements)
          EXPECT_TRUE(records.insert(e.ea).second) << trace.label << ": a record again";
      }
    }
  }
}

// Whole textures kept for later tiles leave less for the slots, so more fields stream; the
// windows differ, the bytes do not.
TEST(SpuJobTiles, StreamedFieldsGiveTheSameBytes) {
  struct Case {
    const char* what;
    apply::FieldSet fields;
    GBuffer g;
    std::uint32_t tile, lsKib;
  };
  std::vector<Case> cases;
  {
    const test::BakedScene& baked = bakedScene("sphere_plane");
    apply::FieldSet big;  // 64^3 RGBA8 = 1 MiB around the sphere
    big.fields.push_back(test::sphereConeField(
        baked.scene, "Sphere", Box{{-3, -0.5, -3}, {3, 5, 3}}, {64, 64, 64}, {0, 2, 0}, 1.0));
    cases.push_back(
        {"1 MiB field", std::move(big), test::renderGBuffer(baked, "0", 160, 90), 32, 96});
  }
  {
    const auto [g, fields] = frameOf("street", "StreetView", 240, 135);
    cases.push_back({"street", fields, g, 16, 48});
    cases.push_back({"street", fields, g, 32, 70});
  }
  for (const Case& c : cases) {
    SpuEngineOptions o;
    o.tile = c.tile;
    o.lsKib = c.lsKib;
    const SpuRun single = runSpu(c.g, c.fields, {}, o);
    EXPECT_GT(single.stats.totals().streamedFields, 0u) << c.what;
    for (const auto& [w, h] : {std::pair{2u, 2u}, {3u, 1u}}) {
      o.jobTilesX = w;
      o.jobTilesY = h;
      const SpuRun multi = runSpu(c.g, c.fields, {}, o);
      const std::string what = std::string(c.what) + " tile " + std::to_string(c.tile) + " ls " +
                               std::to_string(c.lsKib) + " jobs " + std::to_string(w) + "x" +
                               std::to_string(h);
      EXPECT_EQ(multi.ao.ao, single.ao.ao) << what;
      EXPECT_GT(multi.stats.totals().streamedFields, 0u) << what;
      for (const SpuJobStats& j : multi.stats.jobs) EXPECT_LE(j.lsHighWater, c.lsKib * 1024);
    }
  }
}

TEST(SpuJobTiles, TheNextJobIsPrefetchedOnceTheLastTileHasBegun) {
  const auto [g, fields] = frameOf("street", "StreetView", 240, 135);
  SpuEngineOptions o;
  o.tile = 32;
  o.jobTilesX = o.jobTilesY = 2;
  o.spus = 3;
  const SpuRun r = runSpu(g, fields, {}, o);
  std::size_t marked = 0;
  for (const JobTrace& trace : r.traces) {
    std::size_t inputs = 0, bodyBegin = 0;
    while (bodyBegin < trace.ops.size() &&
           trace.ops[bodyBegin].phase == JobPhase::PrefetchableInput)
      ++bodyBegin;
    for (const TraceOp& op : trace.ops)
      if (const auto* c = std::get_if<DmaCommandOp>(&op.op); c && c->label == "depth") ++inputs;
    if (inputs > 1) {
      EXPECT_GT(trace.nextJobPrefetchOp, bodyBegin) << trace.label;
      ++marked;
    }
    // Only the last tile's AO bytes (one putl: 32-pixel tiles of a 240-pixel row) stay in
    // flight into the next job, which has a buffer for them.
    EXPECT_EQ(trace.stats.unwaitedCommands, 1u) << trace.label;
  }
  EXPECT_GT(marked, 0u);
  // On each SPU, a job's prefetch begins after the previous job's body has.
  std::vector<JobTiming> jobs = r.timeline.jobs;
  std::sort(jobs.begin(), jobs.end(), [](const JobTiming& a, const JobTiming& b) {
    return std::pair(a.spu, a.fetchStart) < std::pair(b.spu, b.fetchStart);
  });
  for (std::size_t k = 1; k < jobs.size(); ++k)
    if (jobs[k].spu == jobs[k - 1].spu) {
      EXPECT_GE(jobs[k].prefetchStart, jobs[k - 1].start) << jobs[k].label;
    }
  for (const SpuJobStats& j : r.stats.jobs) EXPECT_LE(j.lsHighWater, o.lsKib * 1024) << j.label;
}

TEST(SpuJobTiles, BadJobTilesAndAStoreTooSmallAreClearErrors) {
  for (const auto& [w, h] : {std::pair{0u, 1u}, {1u, 0u}, {17u, 1u}, {1u, 17u}}) {
    SpuEngineOptions o;
    o.jobTilesX = w;
    o.jobTilesY = h;
    EXPECT_THROW(validate(o), std::invalid_argument);
  }
  const auto [g, fields] = frameOf("sphere_plane", "0", 160, 90);
  SpuEngineOptions o;
  o.tile = 64;
  o.lsKib = 96;
  o.jobTilesX = o.jobTilesY = 2;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, {});
  test::expectOverflowNaming(*engine, {"local store overflow", "job 0: 4 tiles from (0,0)",
                                       "--job-tiles 2x2", "--ls-kib 96"});
}

}  // namespace
}  // namespace aof::spu
