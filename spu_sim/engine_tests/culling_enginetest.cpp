// Culling: a tile without receivers fetches no field data, and a field off screen is never
// fetched at all.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "spu_sim/engine_tests/test_scenes.h"

namespace aof::spu {
namespace {

bool touches(const JobTrace& trace, Ea begin, Ea end) {
  for (const TraceOp& op : trace.ops)
    if (const auto* c = std::get_if<DmaCommandOp>(&op.op))
      for (const DmaElement& e : c->elements)
        if (e.ea < end && e.ea + e.size > begin) return true;
  return false;
}

TEST(SpuCulling, EmptyTilesFetchNoFieldAndOffScreenFieldsAreNeverFetched) {
  const test::BakedScene& baked = test::bakedScene("sphere_plane");
  const GBuffer g = test::renderGBuffer(baked, "0", 240, 135);
  apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  ASSERT_EQ(fields.fields.size(), 1u);
  // A second copy of the sphere's field, far behind the camera.
  apply::FieldInstance away = fields.fields[0];
  away.worldFromObject =
      glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, 500)) * away.worldFromObject;
  away.objectFromWorld = glm::inverse(away.worldFromObject);
  fields.fields.push_back(away);

  SpuEngineOptions o;
  o.tile = 16;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, {});
  const test::Difference d = test::difference(test::referenceAo(g, fields, {}), engine->run());
  EXPECT_LE(d.worst, 1.0 / 255);

  const FrameMemory& frame = engine->frame();
  EXPECT_EQ(frame.tableEntryOf[0], 0);
  EXPECT_EQ(frame.tableEntryOf[1], -1) << "the field behind the camera is not in the table";
  const Ea awayBegin = frame.textureEa[1], awayEnd = awayBegin + fields.fields[1].bytes;
  const Ea sphereBegin = frame.textureEa[0], sphereEnd = sphereBegin + fields.fields[0].bytes;
  const Ea recordsBegin = frame.layout.evalTableEa,
           recordsEnd = recordsBegin + 256 * frame.layout.fieldCount;
  std::size_t empty = 0, fetching = 0;
  for (std::size_t j = 0; j < engine->traces().size(); ++j) {
    const JobTrace& trace = engine->traces()[j];
    EXPECT_FALSE(touches(trace, awayBegin, awayEnd)) << trace.label;
    if (engine->stats().jobs[j].tile.empty) {
      ++empty;
      EXPECT_FALSE(touches(trace, sphereBegin, sphereEnd)) << trace.label;
      EXPECT_FALSE(touches(trace, recordsBegin, recordsEnd)) << trace.label;
      EXPECT_EQ(engine->stats().jobs[j].tile.texturePieces, 0u);
    }
    fetching += touches(trace, sphereBegin, sphereEnd);
  }
  EXPECT_GT(empty, 10u) << "the sky should leave empty tiles";
  EXPECT_GT(fetching, 0u);
  EXPECT_LT(fetching, engine->traces().size() - empty)
      << "tiles the sphere's box misses fetch nothing either";
}

}  // namespace
}  // namespace aof::spu

namespace aof::spu {
namespace {

TEST(SpuCulling, NoFieldsMeansNoFieldDmaAndNoOcclusion) {
  const test::BakedScene& baked = test::bakedScene("box_plane");
  const GBuffer g = test::renderGBuffer(baked, "0", 96, 54);
  for (bool prefetchNormals : {true, false}) {
    SpuEngineOptions o;
    o.prefetchNormals = prefetchNormals;
    auto engine = makeSpuEngine(o);
    engine->prepare(g, apply::FieldSet{}, {});
    const AoImage ao = engine->run();
    for (std::size_t i = 0; i < ao.ao.size(); ++i) EXPECT_EQ(ao.ao[i], 1.0f);
    for (const JobTrace& trace : engine->traces()) {
      for (const TraceOp& op : trace.ops) {
        if (const auto* c = std::get_if<DmaCommandOp>(&op.op)) {
          const bool gbuffer =
              c->label == "depth" ||
              (prefetchNormals && (c->label == "normals" || c->label == "receiver classes"));
          EXPECT_TRUE(gbuffer || c->label.starts_with("AO bytes")) << c->label;
        }
      }
    }
  }
}

}  // namespace
}  // namespace aof::spu
