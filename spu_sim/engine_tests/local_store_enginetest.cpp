// The local store: a job that does not fit fails with a clear message; a field larger than
// the texture budget is streamed in windows and still gives the reference's answer; the
// high-water mark never passes the store.
#include <gtest/gtest.h>

#include "spu_sim/engine_tests/test_scenes.h"

namespace aof::spu {
namespace {

using test::bakedScene;

TEST(SpuLocalStore, ATileThatDoesNotFitIsAClearError) {
  const test::BakedScene& baked = bakedScene("sphere_plane");
  const GBuffer g = test::renderGBuffer(baked, "0", 160, 90);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  SpuEngineOptions o;
  o.tile = 64;
  o.lsKib = 40;  // 8 KiB above the reserve; the tile's depth alone is 16 KiB
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, {});
  test::expectOverflowNaming(
      *engine, {"local store overflow", "tile (0,0)", "--ls-kib 40", "'depth'", "16384 bytes"});
}

TEST(SpuLocalStore, BadOptionsAreRefused) {
  for (std::uint32_t spus : {0u, 65u}) {
    SpuEngineOptions o;
    o.spus = spus;
    EXPECT_THROW(validate(o), std::invalid_argument);
  }
  for (std::uint32_t tile : {4u, 10u, 260u}) {
    SpuEngineOptions o;
    o.tile = tile;
    EXPECT_THROW(validate(o), std::invalid_argument);
  }
  SpuEngineOptions o;
  o.lsKib = 32;  // all reserve
  EXPECT_THROW(validate(o), std::invalid_argument);
}

void expectStreamedAndCorrect(const apply::FieldSet& fields, const GBuffer& g, std::uint32_t tile,
                              std::uint32_t lsKib) {
  const AoImage reference = test::referenceAo(g, fields, {});
  SpuEngineOptions o;
  o.tile = tile;
  o.lsKib = lsKib;
  o.spus = 4;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, {});
  const test::Difference d = test::difference(reference, engine->run());
  EXPECT_EQ(d.maskMismatches, 0u);
  EXPECT_LE(d.worst, 1.0 / 255) << "tile " << tile << " ls " << lsKib;
  const SpuFrameStats::Totals t = engine->stats().totals();
  EXPECT_GT(t.streamedFields, 0u) << "tile " << tile << " ls " << lsKib;
  EXPECT_GT(t.fieldPieces, t.tilesWithFields) << "more windows than tiles: streamed in pieces";
  EXPECT_LE(t.lsHighWater, lsKib * 1024);
  for (const SpuJobStats& j : engine->stats().jobs) {
    EXPECT_LE(j.lsHighWater, lsKib * 1024);
    EXPECT_LT(j.tile.textureBytes, 1u << 20) << j.label << ": only the touched slabs move";
  }
  std::size_t occluded = 0;
  for (std::size_t i = 0; i < reference.ao.size(); ++i)
    occluded += reference.valid[i] > 0.5f && reference.ao[i] < 0.95f;
  EXPECT_GT(occluded, 200u);
}

TEST(SpuLocalStore, AFieldLargerThanTheStoreIsStreamedInWindowsAndMatches) {
  const test::BakedScene& baked = bakedScene("sphere_plane");
  const GBuffer g = test::renderGBuffer(baked, "0", 160, 90);
  // 64^3 RGBA8 = 1 MiB around the sphere (radius 1 at (0, 2, 0)).
  apply::FieldSet fields;
  fields.fields.push_back(test::sphereConeField(
      baked.scene, "Sphere", Box{{-3, -0.5, -3}, {3, 5, 3}}, {64, 64, 64}, {0, 2, 0}, 1.0));
  ASSERT_EQ(fields.fields[0].bytes, 1u << 20);
  expectStreamedAndCorrect(fields, g, 64, 256);
  expectStreamedAndCorrect(fields, g, 32, 96);
}

TEST(SpuLocalStore, BakedFieldsStreamWhenTheStoreIsSmall) {
  const test::BakedScene& baked = bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  expectStreamedAndCorrect(fields, g, 16, 46);  // about 3 KiB left for texture slots
}

}  // namespace
}  // namespace aof::spu
