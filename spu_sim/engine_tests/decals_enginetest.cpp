// AO decals on the SPU engine (decal_pass.h): the kernel's DXT5 decode is libsquish's bit for
// bit; the engine matches the reference within 2/255 wherever decals fall, for every SPU count
// and tile; a decal off screen is never fetched; decal blocks count against the local store.
#include <gtest/gtest.h>

#include <squish.h>

#include <cstring>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "spu_sim/dxt5_decode.h"
#include "spu_sim/engine_tests/test_scenes.h"
#include "spu_sim/frame_memory.h"
#include "spu_sim/spu_stats.h"

#include <nlohmann/json.hpp>

namespace aof::spu {
namespace {

using test::bakedScene;
using test::difference;

TEST(SpuDecals, Dxt5DecodeIsBitExactWithLibsquish) {
  std::mt19937 random(5);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int n = 0; n < 20000; ++n) {
    std::uint8_t block[16];
    for (std::uint8_t& b : block) b = static_cast<std::uint8_t>(byte(random));
    // Both alpha modes and both colour endpoint orders, equal endpoints included.
    if (n % 4 == 1) std::swap(block[0], block[1]);
    if (n % 8 == 2) block[1] = block[0];
    if (n % 8 == 3) std::swap(block[8], block[10]), std::swap(block[9], block[11]);
    if (n % 16 == 4) block[10] = block[8], block[11] = block[9];
    std::uint8_t expected[64], got[64];
    squish::Decompress(expected, block, squish::kDxt5);
    decodeDxt5Block(block, got, 16);
    ASSERT_EQ(std::memcmp(expected, got, 64), 0) << "block " << n;
  }
}

// Every decal of the scene against the reference for every SPU count and tile.
void expectMatchesReferenceWithDecals(const std::string& sceneName) {
  const test::BakedScene& baked = bakedScene(sceneName);
  const GBuffer g = test::renderGBuffer(baked, test::defaultCamera(sceneName), 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  ASSERT_FALSE(fields.decals.empty()) << sceneName << " has no decals";
  const apply::ApplySettings s;
  const AoImage reference = test::referenceAo(g, fields, s);
  apply::FieldSet withoutDecals = fields;
  withoutDecals.decals.clear();
  // The decals matter in this image: without them the reference differs by more than the tolerance.
  EXPECT_GT(difference(reference, test::referenceAo(g, withoutDecals, s)).worst, 4.0 / 255)
      << sceneName;
  for (std::uint32_t tile : {16u, 32u, 64u})
    for (std::uint32_t spus = 1; spus <= 6; ++spus) {
      SpuEngineOptions o;
      o.spus = spus;
      o.tile = tile;
      auto engine = makeSpuEngine(o);
      engine->prepare(g, fields, s);
      const test::Difference d = difference(reference, engine->run());
      EXPECT_EQ(d.maskMismatches, 0u) << sceneName << " tile " << tile << " spus " << spus;
      EXPECT_LE(d.worst, 2.0 / 255) << sceneName << " tile " << tile << " spus " << spus;
      std::uint64_t blockBytes = 0;
      for (const SpuJobStats& j : engine->stats().jobs) {
        blockBytes += j.tile.decalBlockBytes;
        EXPECT_LE(j.lsHighWater, o.lsKib * 1024);
      }
      EXPECT_GT(blockBytes, 0u);
    }
}

TEST(SpuDecals, MatchesTheReferenceOnDiscPlane) {
  expectMatchesReferenceWithDecals("disc_plane");
}
TEST(SpuDecals, MatchesTheReferenceOnSlabPlane) {
  expectMatchesReferenceWithDecals("slab_plane");
}
TEST(SpuDecals, MatchesTheReferenceOnTheStreet) {
  expectMatchesReferenceWithDecals("street");
}

// Per-block culling: on the street the decal passes run over fewer pixels than the decals'
// rectangles in the tiles they survive (the result is checked above for every tile size).
TEST(SpuDecals, TheEvaluatePassRunsOnlyOverTheBlocksTheDecalsCover) {
  const test::BakedScene& baked = bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 480, 270);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  SpuEngineOptions o;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, apply::ApplySettings{});
  EXPECT_LE(difference(test::referenceAo(g, fields, apply::ApplySettings{}), engine->run()).worst,
            2.0 / 255);
  std::uint64_t rectangle = 0, evaluated = 0;
  for (const SpuJobStats& j : engine->stats().jobs) {
    rectangle += j.tile.decalRectanglePixels;
    evaluated += j.tile.decalPixelsEvaluated;
    EXPECT_LE(j.tile.decalPixelsEvaluated, j.tile.decalRectanglePixels);
  }
  EXPECT_GT(evaluated, 0u);
  EXPECT_LT(evaluated, rectangle * 3 / 4);
}

// A store too small for a decal's touched blocks: they come in windows, and the result holds.
TEST(SpuDecals, DecalsAreFetchedInWindowsWhenTheStoreIsSmall) {
  const test::BakedScene& baked = bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  const AoImage reference = test::referenceAo(g, fields, apply::ApplySettings{});
  SpuEngineOptions o;
  o.tile = 16;
  o.lsKib = 46;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, apply::ApplySettings{});
  EXPECT_LE(difference(reference, engine->run()).worst, 2.0 / 255);
  std::size_t windowed = 0;
  for (const JobTrace& t : engine->traces())
    for (const TraceOp& op : t.ops)
      if (const auto* dma = std::get_if<DmaCommandOp>(&op.op)) {
        windowed += dma->label.find(" x ") != std::string::npos && dma->label.find("decal") == 0;
      }
  EXPECT_GT(windowed, 0u);
  for (const SpuJobStats& j : engine->stats().jobs) EXPECT_LE(j.lsHighWater, o.lsKib * 1024);
}

TEST(SpuDecals, ADecalOffScreenIsNeverFetchedAndBlocksCountAgainstTheStore) {
  const test::BakedScene& baked = bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  ASSERT_GE(fields.decals.size(), 2u);
  // Decal 0 far behind the camera's back and below the ground: no pixel can see it.
  apply::DecalInstance& moved = fields.decals[0];
  const glm::dmat4 away = glm::translate(glm::dmat4(1.0), glm::dvec3(1e4, -1e4, 1e4));
  moved.worldFromDecal = away * moved.worldFromDecal;
  moved.decalFromWorld = glm::inverse(moved.worldFromDecal);
  SpuEngineOptions o;
  o.tile = 32;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, apply::ApplySettings{});
  const AoImage ao = engine->run();
  EXPECT_LE(difference(test::referenceAo(g, fields, apply::ApplySettings{}), ao).worst, 2.0 / 255);
  for (const JobTrace& t : engine->traces())
    for (const TraceOp& op : t.ops)
      if (const auto* dma = std::get_if<DmaCommandOp>(&op.op)) {
        EXPECT_EQ(dma->label.find("decal 0 "), std::string::npos) << t.label << ": " << dma->label;
      }

  // Decal blocks and their texels are local-store buffers: with the fields left out, a tile
  // that fetched decal blocks has its high-water mark above the same tile without decals by
  // at least the blocks.
  apply::FieldSet decalsOnly = fields, none = fields;
  decalsOnly.fields.clear();
  none.fields.clear();
  none.decals.clear();
  auto withDecals = makeSpuEngine(o), plain = makeSpuEngine(o);
  withDecals->prepare(g, decalsOnly, apply::ApplySettings{});
  withDecals->run();
  plain->prepare(g, none, apply::ApplySettings{});
  plain->run();
  std::size_t decalTiles = 0;
  for (std::size_t j = 0; j < withDecals->stats().jobs.size(); ++j) {
    const SpuJobStats& a = withDecals->stats().jobs[j];
    const SpuJobStats& b = plain->stats().jobs[j];
    if (a.tile.decalBlockBytes == 0) continue;
    ++decalTiles;
    EXPECT_GE(a.lsHighWater, b.lsHighWater + a.tile.decalBlockBytes) << a.label;
    EXPECT_GE(a.dmaBytesIn, b.dmaBytesIn + a.tile.decalBlockBytes) << a.label;
  }
  EXPECT_GT(decalTiles, 0u);
  // Tiles the PPU did not bin a decal to do no decal DMA at all.
  for (std::size_t j = 0; j < engine->traces().size(); ++j)
    if (!engine->frame().layout.decals.reaches(static_cast<std::uint32_t>(j)))
      for (const TraceOp& op : engine->traces()[j].ops)
        if (const auto* dma = std::get_if<DmaCommandOp>(&op.op)) {
          EXPECT_EQ(dma->label.find("decal"), std::string::npos) << engine->traces()[j].label;
        }
}

// --stats: each job's decal bytes are those of its decal DMA (cull table, records, blocks; the
// trace's commands labelled "decal"), 16 per DXT5 block, its decal cycles those of its decal
// compute segments, and the frame's decal totals their sums.
TEST(SpuDecals, TheStatsCountEachJobsDecalBytesBlocksAndCycles) {
  const test::BakedScene& baked = bakedScene("street");
  const GBuffer g = test::renderGBuffer(baked, "StreetView", 240, 135);
  const apply::FieldSet fields =
      apply::loadFieldSet(baked.scene, baked.fields, apply::FieldFormat::Rgba8);
  SpuEngineOptions o;
  o.tile = 32;
  auto engine = makeSpuEngine(o);
  engine->prepare(g, fields, apply::ApplySettings{});
  engine->run();
  const SpuFrameStats& stats = engine->stats();
  const nlohmann::json json = toJson(stats);
  std::uint64_t bytes = 0, blocks = 0, cycles = 0;
  std::uint32_t tiles = 0;
  for (std::size_t j = 0; j < stats.jobs.size(); ++j) {
    const SpuJobStats& s = stats.jobs[j];
    std::uint64_t dmaBytes = 0, computeCycles = 0;
    for (const TraceOp& op : engine->traces()[j].ops) {
      if (const auto* dma = std::get_if<DmaCommandOp>(&op.op);
          dma && dma->label.starts_with("decal"))
        dmaBytes += dma->size;
      if (const auto* c = std::get_if<ComputeOp>(&op.op);
          c && c->label.find("decal") != std::string::npos)
        computeCycles += c->cycles;
    }
    EXPECT_EQ(s.tile.decalBlockBytes + s.tile.decalTableBytes, dmaBytes) << s.label;
    EXPECT_EQ(s.tile.decalBlockBytes, 16u * s.tile.decalBlocksFetched) << s.label;
    EXPECT_EQ(s.tile.decalCycles, computeCycles) << s.label;
    EXPECT_EQ(json["jobs"][j]["decal_dma_bytes"].get<std::uint64_t>(), dmaBytes) << s.label;
    EXPECT_EQ(json["jobs"][j]["decal_blocks_fetched"].get<std::uint64_t>(),
              s.tile.decalBlocksFetched);
    bytes += dmaBytes;
    blocks += s.tile.decalBlocksFetched;
    cycles += computeCycles;
    tiles += s.tile.decalsApplied > 0;
  }
  EXPECT_GT(blocks, 0u);
  EXPECT_GT(tiles, 0u);
  EXPECT_EQ(json["totals"]["decal_dma_bytes"].get<std::uint64_t>(), bytes);
  EXPECT_EQ(json["totals"]["decal_blocks_fetched"].get<std::uint64_t>(), blocks);
  EXPECT_EQ(json["totals"]["decal_cycles"].get<std::uint64_t>(), cycles);
  EXPECT_EQ(json["totals"]["tiles_with_decals"].get<std::uint32_t>(), tiles);
}

}  // namespace
}  // namespace aof::spu
