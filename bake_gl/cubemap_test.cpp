#include "bake_gl/cubemap.h"

#include <numbers>

#include <gtest/gtest.h>

namespace aof::bake {
namespace {

TEST(Cubemap, FacesAreProperRotations) {
  for (const CubeFace& f : cubeFaces()) {
    EXPECT_NEAR(glm::dot(glm::cross(f.right, f.up), -f.forward), 1.0, 1e-12);
  }
}

TEST(Cubemap, SolidAnglesSumToFourPi) {
  for (int n : {1, 2, 7, 32}) {
    CubemapTable t(n);
    double sum = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) sum += t.solidAngle(i, j);
    EXPECT_NEAR(6 * sum, 4 * std::numbers::pi, 1e-12) << n;
  }
}

TEST(Cubemap, TexelSolidAngleMatchesDifferentialForm) {
  CubemapTable t(64);
  const double du = 2.0 / 64;
  for (int i : {0, 17, 31, 63}) {
    const double u = -1 + (i + 0.5) * du, v = u;
    EXPECT_NEAR(t.solidAngle(i, i), du * du / std::pow(1 + u * u + v * v, 1.5), 1e-6);
  }
}

TEST(Cubemap, DirectionsCoverEachFace) {
  CubemapTable t(4);
  for (int f = 0; f < 6; ++f)
    EXPECT_GT(glm::dot(t.direction(f, 1, 2), cubeFaces()[f].forward), 0.5);
  // Column grows along `right`, GL row along `up`.
  EXPECT_GT(glm::dot(t.direction(4, 3, 0) - t.direction(4, 0, 0), cubeFaces()[4].right), 0.0);
  EXPECT_GT(glm::dot(t.direction(4, 0, 3) - t.direction(4, 0, 0), cubeFaces()[4].up), 0.0);
}

}  // namespace
}  // namespace aof::bake
