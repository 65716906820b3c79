#include "bake_gl/field_fixup.h"

#include <gtest/gtest.h>

namespace aof::bake {
namespace {

FieldVolume uniform(glm::ivec3 res, float a) {
  FieldVolume f;
  f.res = res;
  f.box = {{0, 0, 0}, glm::dvec3(res)};
  f.voxels.assign(f.voxelCount(), glm::vec4(0, 1, 0, a));
  return f;
}

TEST(Boundary, FadeZeroesOnlyTheShell) {
  FieldVolume f = uniform({5, 5, 5}, 0.4f);
  f.boundary = Boundary::Fade;
  applyBoundary(f);
  EXPECT_FLOAT_EQ(f.shellMaxA, 0.4f);
  EXPECT_EQ(f.voxels[f.index(0, 2, 2)].w, 0.0f);
  EXPECT_EQ(f.voxels[f.index(4, 4, 4)].w, 0.0f);
  EXPECT_EQ(f.voxels[f.index(2, 2, 2)].w, 0.4f);
}

TEST(Boundary, MaxRemapsEverything) {
  FieldVolume f = uniform({5, 5, 5}, 0.2f);
  f.voxels[f.index(2, 2, 2)].w = 0.6f;
  f.boundary = Boundary::Max;
  applyBoundary(f);
  EXPECT_EQ(f.voxels[f.index(0, 0, 0)].w, 0.0f);
  EXPECT_NEAR(f.voxels[f.index(2, 2, 2)].w, 0.5f, 1e-6);
}

TEST(Boundary, MaxWithNothingOccludedDoesNotDivideByZero) {
  FieldVolume f = uniform({3, 3, 3}, 0.0f);
  f.boundary = Boundary::Max;
  applyBoundary(f);
  for (const auto& v : f.voxels) EXPECT_EQ(v.w, 0.0f);
}

TEST(Boundary, MaxWithAFullyOccludedShellGivesZeroNotNaN) {
  FieldVolume f = uniform({3, 3, 3}, 1.0f);
  f.boundary = Boundary::Max;
  applyBoundary(f);
  for (const auto& v : f.voxels) EXPECT_EQ(v.w, 0.0f);
}

TEST(Interior, FilledFromExteriorNeighbours) {
  FieldVolume f = uniform({5, 5, 5}, 0.3f);
  std::vector<uint8_t> interior(f.voxelCount(), 0);
  for (int z = 1; z < 4; ++z)
    for (int y = 1; y < 4; ++y)
      for (int x = 1; x < 4; ++x) {
        interior[f.index(x, y, z)] = 1;
        f.voxels[f.index(x, y, z)] = glm::vec4(1, 0, 0, 1.0f);  // garbage from back faces
      }
  EXPECT_EQ(fixInteriorVoxels(f, interior), 27u);
  for (const auto& v : f.voxels) {
    EXPECT_NEAR(v.w, 0.3f, 1e-6);
    EXPECT_NEAR(v.y, 1.0f, 1e-6);
  }
}

TEST(Interior, AllInteriorKeepsItsBake) {
  FieldVolume f = uniform({1, 1, 1}, 1.0f);
  std::vector<uint8_t> interior(1, 1);
  EXPECT_EQ(fixInteriorVoxels(f, interior), 0u);
  EXPECT_EQ(f.voxels[0].w, 1.0f);
}

}  // namespace
}  // namespace aof::bake
