// The SPU engine against the reference engine on baked scenes: every pixel within 1/255 and
// the same valid mask, for every SPU count and tile size; and the same bytes every time.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "spu_sim/engine_tests/test_scenes.h"
#include "spu_sim/trace_json.h"

namespace aof::spu {
namespace {

using test::bakedScene;
using test::difference;

void expectMatchesReferenceForEverySpuCountAndTile(const std::string& sceneName,
                                                   const apply::ApplySettings& s) {
  const test::BakedScene& baked = bakedScene(sceneName);
  const GBuffer g = test::renderGBuffer(baked, test::defaultCamera(sceneName), 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  const AoImage reference = test::referenceAo(g, fields, s);
  std::size_t occluded = 0;
  for (std::size_t i = 0; i < reference.ao.size(); ++i)
    occluded += reference.valid[i] > 0.5f && reference.ao[i] < 0.99f;
  EXPECT_GT(occluded, 100u) << "the test image shows almost no occlusion";
  for (std::uint32_t tile : {16u, 32u, 64u})
    for (std::uint32_t spus = 1; spus <= 6; ++spus) {
      SpuEngineOptions o;
      o.spus = spus;
      o.tile = tile;
      auto engine = makeSpuEngine(o);
      engine->prepare(g, fields, s);
      const test::Difference d = difference(reference, engine->run());
      EXPECT_EQ(d.maskMismatches, 0u) << sceneName << " tile " << tile << " spus " << spus;
      EXPECT_GT(d.compared, 1000u);
      EXPECT_LE(d.worst, 1.0 / 255) << sceneName << " tile " << tile << " spus " << spus;
      EXPECT_LE(engine->stats().totals().lsHighWater, o.lsKib * 1024);
      EXPECT_EQ(engine->timeline().spuCount, spus);
    }
}

TEST(SpuEngine, MatchesTheReferenceOnTheStreet) {
  expectMatchesReferenceForEverySpuCountAndTile("street", apply::ApplySettings{});
}

TEST(SpuEngine, MatchesTheReferenceOnSpherePlane) {
  expectMatchesReferenceForEverySpuCountAndTile("sphere_plane", apply::ApplySettings{});
}

TEST(SpuEngine, MatchesTheReferenceOnBoxPlane) {
  expectMatchesReferenceForEverySpuCountAndTile("box_plane", apply::ApplySettings{});
}

TEST(SpuEngine, MatchesTheReferenceWithTheConeModelAndOffsetsEverywhere) {
  const test::BakedScene& baked = bakedScene("street");
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  for (const char* camera : {"StreetView", "Overview"}) {
    const GBuffer g =
        test::renderGBuffer(baked, camera, 200, 113);  // partial tiles, width not a multiple of 16
    for (apply::ApplySettings s :
         {apply::ApplySettings{OcclusionModel::Cone, 0.5, apply::OffsetScope::All},
          apply::ApplySettings{OcclusionModel::Cap, 1.0, apply::OffsetScope::All},
          apply::ApplySettings{OcclusionModel::Cap, 0.0, apply::OffsetScope::Self}}) {
      const AoImage reference = test::referenceAo(g, fields, s);
      for (std::uint32_t tile : {12u, 40u}) {
        SpuEngineOptions o;
        o.tile = tile;
        o.prefetchNormals = tile == 40;  // and normals fetched on demand
        auto engine = makeSpuEngine(o);
        engine->prepare(g, fields, s);
        const test::Difference d = difference(reference, engine->run());
        EXPECT_EQ(d.maskMismatches, 0u);
        EXPECT_LE(d.worst, 1.0 / 255) << camera << " model " << apply::toString(s.model)
                                      << " offset " << s.normalOffset << " tile " << tile;
      }
    }
  }
}

TEST(SpuEngine, SameBytesAndTimelineOnEveryRunAndHostThreadCount) {
  const test::BakedScene& baked = bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  SpuEngineOptions o;
  o.tile = 32;
  o.hostThreads = 1;
  auto one = makeSpuEngine(o);
  o.hostThreads = 3;
  auto three = makeSpuEngine(o);
  one->prepare(g, fields, {});
  three->prepare(g, fields, {});
  const AoImage a = one->run(), b = three->run(), c = three->run();
  EXPECT_EQ(a.ao, b.ao);
  EXPECT_EQ(b.ao, c.ao);
  EXPECT_EQ(a.valid, b.valid);
  const std::string traceA = chromeTrace(one->timeline()).dump();
  EXPECT_EQ(traceA, chromeTrace(three->timeline()).dump());
  EXPECT_EQ(toJson(one->stats()).dump(), toJson(three->stats()).dump());
}

TEST(SpuEngine, FloatFieldsAreRefusedClearly) {
  const test::BakedScene& baked = bakedScene("sphere_plane");
  const GBuffer g = test::renderGBuffer(baked, "0", 64, 36);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Float);
  auto engine = makeSpuEngine();
  try {
    engine->prepare(g, fields,
                    apply::ApplySettings{OcclusionModel::Cap, 0.5, apply::OffsetScope::Self,
                                         apply::FieldFormat::Float});
    ADD_FAILURE() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("RGBA8"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aof::spu
