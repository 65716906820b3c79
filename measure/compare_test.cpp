#include "measure/compare.h"

#include <cmath>

#include <gtest/gtest.h>

#include "base/error.h"

namespace aof::measure {
namespace {

AoImage image(int w, int h, std::vector<float> ao, std::vector<float> valid = {}) {
  AoImage img;
  img.width = w;
  img.height = h;
  img.ao = std::move(ao);
  img.valid = valid.empty() ? std::vector<float>(img.ao.size(), 1.0f) : std::move(valid);
  return img;
}

TEST(Compare, KnownStatistics) {
  // Errors a - b over the compared pixels: +0.1, -0.2, +0.3, 0, +0.4 (pixel 5 invalid in b,
  // pixel 6 NaN in a, pixel 7 background in a).
  const float nan = std::nanf("");
  const AoImage a =
      image(4, 2, {0.6f, 0.3f, 0.9f, 1.0f, 0.8f, 0.2f, nan, 0.0f}, {1, 1, 1, 1, 1, 1, 1, 0});
  const AoImage b =
      image(4, 2, {0.5f, 0.5f, 0.6f, 1.0f, 0.4f, 0.9f, 0.5f, 1.0f}, {1, 1, 1, 1, 1, 0, 1, 1});
  const ImageStats s = compare(a, b);
  EXPECT_EQ(s.count, 5u);
  EXPECT_NEAR(s.mae, (0.1 + 0.2 + 0.3 + 0.0 + 0.4) / 5, 1e-6);
  EXPECT_NEAR(s.rmse, std::sqrt((0.01 + 0.04 + 0.09 + 0.0 + 0.16) / 5), 1e-6);
  EXPECT_NEAR(s.bias, (0.1 - 0.2 + 0.3 + 0.0 + 0.4) / 5, 1e-6);
  EXPECT_NEAR(s.max, 0.4, 1e-6);
  // Nearest rank: ceil(0.99 * 5) = 5th smallest |e|.
  EXPECT_NEAR(s.p99, 0.4, 1e-6);
}

TEST(Compare, P99IsTheNearestRank) {
  // |e| = 0.001 * k for k = 1..200: ceil(0.99 * 200) = 198 -> 0.198; max 0.2.
  std::vector<float> a(200), b(200, 0.5f);
  for (int k = 1; k <= 200; ++k) a[(k * 37) % 200] = 0.5f + ((k % 2) ? 1.0f : -1.0f) * 0.001f * k;
  const ImageStats s = compare(image(20, 10, a), image(20, 10, b));
  EXPECT_EQ(s.count, 200u);
  EXPECT_NEAR(s.p99, 0.198, 1e-6);
  EXPECT_NEAR(s.max, 0.2, 1e-6);
  EXPECT_NEAR(s.mae, 0.001 * 201 / 2, 1e-6);
  EXPECT_NEAR(s.bias, -0.0005, 1e-6);  // +1 -2 +3 ... -200 = -100, times 0.001 / 200
}

TEST(Compare, BelowKeepsPixelsOccludedInEitherImage) {
  const AoImage a = image(4, 1, {1.0f, 0.5f, 1.0f, 0.9995f});
  const AoImage b = image(4, 1, {0.8f, 1.0f, 1.0f, 1.0f});
  CompareOptions o;
  o.occludedBelow = 0.999;
  const ImageStats s = compare(a, b, o);
  EXPECT_EQ(s.count, 2u);  // pixel 0 (b occluded) and 1 (a occluded)
  EXPECT_NEAR(s.mae, (0.2 + 0.5) / 2, 1e-6);
  EXPECT_NEAR(s.bias, (0.2 - 0.5) / 2, 1e-6);
  EXPECT_EQ(compare(a, b).count, 4u);
}

TEST(Compare, NothingToCompareGivesNaN) {
  const ImageStats s = compare(image(2, 1, {1, 1}, {0, 0}), image(2, 1, {1, 1}));
  EXPECT_EQ(s.count, 0u);
  EXPECT_TRUE(std::isnan(s.mae) && std::isnan(s.rmse) && std::isnan(s.bias) && std::isnan(s.p99) &&
              std::isnan(s.max));
}

TEST(Compare, SizeMismatchNamesBothImages) {
  CompareOptions o;
  o.nameA = "truth.exr";
  o.nameB = "gl.exr";
  try {
    compare(image(3, 2, std::vector<float>(6, 1.0f)), image(2, 3, std::vector<float>(6, 1.0f)), o);
    FAIL() << "expected aof::Error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("truth.exr is 3x2"), std::string::npos) << m;
    EXPECT_NE(m.find("gl.exr is 2x3"), std::string::npos) << m;
  }
}

TEST(Compare, RejectsInconsistentChannels) {
  AoImage a = image(2, 2, {1, 1, 1, 1});
  a.valid.resize(3);
  EXPECT_THROW(compare(a, image(2, 2, {1, 1, 1, 1})), Error);
}

}  // namespace
}  // namespace aof::measure
