#include <unistd.h>

#include "base/decal.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "base/error.h"

namespace aof {
namespace {

// Smooth layers falling with height and with distance from a centre, like a real decal.
DecalImage sampleDecal(glm::ivec2 res) {
  DecalImage d;
  d.res = res;
  d.frame = {{-1, 0, -2}, {2, 0, 0}, {0, 0, 4}, {0, 0.5, 0}};
  d.boundary = Boundary::Max;
  d.method = "heightfield";
  d.edgeMax = 0.125f;
  d.layers.resize(d.texelCount());
  for (int y = 0; y < res.y; ++y)
    for (int x = 0; x < res.x; ++x) {
      const double r = std::hypot((x + 0.5) / res.x - 0.5, (y + 0.5) / res.y - 0.5);
      for (int k = 0; k < kDecalLayers; ++k)
        d.layers[d.index(x, y)][k] =
            static_cast<float>(std::exp(-6 * r) * (1.0 - kDecalLayerHeight[k]) * 0.8);
    }
  return d;
}

TEST(Decal, ExrRoundTripIsLossless) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("aof_decal_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const DecalImage d = sampleDecal({12, 8});
  writeDecalExr(d, dir / "d.aodecal.exr");
  const DecalImage e = readDecalExr(dir / "d.aodecal.exr");
  EXPECT_EQ(e.res, d.res);
  EXPECT_EQ(e.frame.origin, d.frame.origin);
  EXPECT_EQ(e.frame.n, d.frame.n);
  EXPECT_EQ(e.boundary, Boundary::Max);
  EXPECT_EQ(e.method, "heightfield");
  ASSERT_EQ(e.layers.size(), d.layers.size());
  for (size_t i = 0; i < d.layers.size(); ++i) EXPECT_EQ(e.layers[i], d.layers[i]);
}

// DXT5 stores each 4x4 block as two endpoints and an index per texel: the error bound of a
// block grows with the block's range.  Alpha (the plane layer) has 8 levels and 8-bit
// endpoints; the colour block 4 levels on a line between 5:6:5 endpoints.
void expectBlockwiseBounds(const DecalImage& d) {
  const RuntimeDecal r = toRuntime(d);
  const std::vector<glm::u8vec4> t = decodeDecalTexels(r);
  ASSERT_EQ(t.size(), d.texelCount());
  for (int by = 0; by < r.header.blocks.y; ++by)
    for (int bx = 0; bx < r.header.blocks.x; ++bx) {
      glm::vec4 lo(1.0f), hi(0.0f);
      for (int y = by * 4; y < std::min(by * 4 + 4, d.res.y); ++y)
        for (int x = bx * 4; x < std::min(bx * 4 + 4, d.res.x); ++x) {
          lo = glm::min(lo, d.layers[d.index(x, y)]);
          hi = glm::max(hi, d.layers[d.index(x, y)]);
        }
      for (int y = by * 4; y < std::min(by * 4 + 4, d.res.y); ++y)
        for (int x = bx * 4; x < std::min(bx * 4 + 4, d.res.x); ++x) {
          const size_t i = d.index(x, y);
          EXPECT_LE(std::abs(t[i][kDecalLayerChannel[0]] / 255.0 - d.layers[i][0]),
                    (hi[0] - lo[0]) / 14.0 + 1.5 / 255)
              << x << "," << y;
          for (int k = 1; k < kDecalLayers; ++k)
            EXPECT_LE(std::abs(t[i][kDecalLayerChannel[k]] / 255.0 - d.layers[i][k]),
                      (hi[k] - lo[k]) / 4.0 + 6.0 / 255)
                << x << "," << y << " layer " << k;
        }
    }
}

TEST(Decal, Dxt5ErrorStaysWithinTheBlockBounds) {
  const DecalImage d = sampleDecal({64, 32});
  const RuntimeDecal r = toRuntime(d);
  EXPECT_EQ(r.header.blocks, glm::ivec2(16, 8));
  EXPECT_EQ(r.blocks.size(), 16u * 8u * 16u);  // one byte per texel
  expectBlockwiseBounds(d);
}

TEST(Decal, PartialBlocksRepeatTheEdge) {
  const DecalImage d = sampleDecal({6, 5});
  EXPECT_EQ(toRuntime(d).header.blocks, glm::ivec2(2, 2));
  expectBlockwiseBounds(d);
}

TEST(Decal, RuntimeRoundTripAndDamage) {
  const RuntimeDecal r = toRuntime(sampleDecal({8, 8}));
  std::vector<std::byte> bytes = encodeRuntimeDecal(r);
  EXPECT_EQ(bytes.size(), 128u + 4u * 16u);
  const RuntimeDecal back = decodeRuntimeDecal(bytes, "mem");
  EXPECT_EQ(back.blocks, r.blocks);
  EXPECT_EQ(back.header.res, r.header.res);
  EXPECT_EQ(back.header.n, r.header.n);
  EXPECT_THROW(decodeRuntimeDecal(std::span(bytes).first(100), "short"), Error);
  std::vector<std::byte> truncated(bytes.begin(), bytes.end() - 1);
  EXPECT_THROW(decodeRuntimeDecal(truncated, "truncated"), Error);
  std::vector<std::byte> badRes = bytes;
  badRes[16] = std::byte{2};  // res.x = 2 < kMinDecalRes
  EXPECT_THROW(decodeRuntimeDecal(badRes, "bad res"), Error);
  std::vector<std::byte> flat = bytes;
  for (int c = 0; c < 12; ++c) flat[76 + c] = std::byte{0};  // n = 0: no volume
  EXPECT_THROW(decodeRuntimeDecal(flat, "flat"), Error);
}

}  // namespace
}  // namespace aof
