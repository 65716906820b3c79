#include "raytrace/ray_scene.h"

#include <limits>

#include <gtest/gtest.h>

#include "base/error.h"
#include "base/shapes.h"

namespace aof::raytrace {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(RayScene, OccludesAlongTheSegmentOnly) {
  const RayScene scene(shapes::quadY(1.0, 0.5));
  EXPECT_TRUE(scene.occluded({0, 0, 0}, {0, 1, 0}, 0.0f, kInf));
  EXPECT_TRUE(scene.occluded({0, 2, 0}, {0, -1, 0}, 0.0f, kInf)) << "back faces occlude too";
  EXPECT_FALSE(scene.occluded({0, 0, 0}, {0, -1, 0}, 0.0f, kInf));
  EXPECT_FALSE(scene.occluded({0, 0, 0}, {0, 1, 0}, 0.0f, 0.99f));
  EXPECT_FALSE(scene.occluded({0, 0, 0}, {0, 1, 0}, 1.01f, kInf));
  EXPECT_FALSE(scene.occluded({0.6f, 0, 0}, {0, 1, 0}, 0.0f, kInf));
  EXPECT_TRUE(scene.occluded({0.6f, 0, 0}, {-0.5f, 1, 0}, 0.0f, kInf));
}

TEST(RayScene, EmptyMeshOccludesNothing) {
  const RayScene scene(TriangleMesh{});
  EXPECT_FALSE(scene.occluded({0, 0, 0}, {0, 1, 0}, 0.0f, kInf));
}

TEST(RayScene, RejectsOutOfRangeIndices) {
  TriangleMesh m = shapes::quadY(0.0, 1.0);
  m.indices[4] = 4;
  EXPECT_THROW(RayScene{m}, Error);
}

}  // namespace
}  // namespace aof::raytrace
