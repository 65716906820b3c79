// The baker against closed forms: a sphere of radius r seen from distance d covers a cap of
// solid angle 2 pi (1 - sqrt(1 - (r/d)^2)), i.e. A = 1 - sqrt(1 - (r/d)^2), centred on the
// direction to the centre.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "bake_gl/field_baker.h"
#include "bake_gl/naive_renderer.h"
#include "base/shapes.h"

namespace aof::bake {
namespace {

struct SphereErrors {
  double maxAError = 0, maxAngleDeg = 0, meanAError = 0;
};

SphereErrors sphereErrors(gl::Backend backend, int cube) {
  auto ctx = gl::createContext(backend);
  const double r = 1.0;
  const TriangleMesh sphere = shapes::uvSphere({0, 0, 0}, r, 256, 128);
  auto renderer = makeNaiveRenderer(*ctx, sphere, cube);
  std::vector<glm::dvec3> eyes;
  for (double d : {1.3, 1.7, 2.5, 4.0, 7.0})
    for (const glm::dvec3& dir :
         {glm::dvec3(1, 0, 0), glm::dvec3(0.3, 0.8, -0.52), glm::dvec3(-0.6, -0.2, 0.77)})
      eyes.push_back(d * glm::normalize(dir));
  std::vector<ConeSums> sums(eyes.size());
  renderer->render(eyes, sums);
  SphereErrors e;
  for (size_t i = 0; i < eyes.size(); ++i) {
    const double d = glm::length(eyes[i]);
    const double expected = 1 - std::sqrt(1 - (r / d) * (r / d));
    const Cone c = toCone(sums[i]);
    const double err = std::abs(c.A - expected);
    e.maxAError = std::max(e.maxAError, err);
    e.meanAError += err / eyes.size();
    const double cosAngle = glm::dot(glm::dvec3(c.axis), -eyes[i] / d);
    e.maxAngleDeg =
        std::max(e.maxAngleDeg, std::acos(std::min(1.0, cosAngle)) * 180 / std::numbers::pi);
    EXPECT_FALSE(isInterior(sums[i]));
  }
  return e;
}

TEST(SphereBake, MatchesTheClosedFormAtCube32) {
  const SphereErrors e = sphereErrors(gl::Backend::Egl, 32);
  EXPECT_LT(e.maxAError, 0.01);
  EXPECT_LT(e.maxAngleDeg, 2.0);
}

TEST(SphereBake, ErrorShrinksAsTheCubemapGrows) {
  const SphereErrors e8 = sphereErrors(gl::Backend::Egl, 8);
  const SphereErrors e32 = sphereErrors(gl::Backend::Egl, 32);
  const SphereErrors e96 = sphereErrors(gl::Backend::Egl, 96);
  EXPECT_LT(e32.meanAError, e8.meanAError);
  EXPECT_LT(e96.meanAError, e32.meanAError);
}

TEST(SphereBake, InsideTheSphereIsInterior) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  auto renderer = makeNaiveRenderer(*ctx, shapes::uvSphere({0, 0, 0}, 1.0), 16);
  std::vector<glm::dvec3> eyes = {{0.1, 0.2, -0.3}};
  std::vector<ConeSums> sums(1);
  renderer->render(eyes, sums);
  EXPECT_TRUE(isInterior(sums[0]));
  EXPECT_NEAR(sums[0].covered, 4 * std::numbers::pi, 1e-6);
}

TEST(SphereBake, EglAndOSMesaAgreeWithin1Over255) {
  const TriangleMesh sphere = shapes::uvSphere({0, 0, 0}, 1.0, 64, 32);
  FieldBakeRequest req;
  req.object = &sphere;
  req.res = {6, 5, 4};
  req.box = sphere.bounds().expanded(0.8);
  req.cube = 24;
  std::vector<uint8_t> texels[2];
  int k = 0;
  for (gl::Backend b : {gl::Backend::Egl, gl::Backend::OSMesa}) {
    GlWorkerPool pool(b, 1);
    texels[k++] = toRuntime(bakeField(pool, req).field).texels;
  }
  ASSERT_EQ(texels[0].size(), texels[1].size());
  for (size_t i = 0; i < texels[0].size(); ++i)
    EXPECT_LE(std::abs(texels[0][i] - texels[1][i]), 1) << i;
}

TEST(SphereBake, ClosedBoxInteriorFixedAndShellZero) {
  const TriangleMesh cube = shapes::box({-1, -1, -1}, {1, 1, 1});
  for (Boundary b : {Boundary::Fade, Boundary::Max}) {
    FieldBakeRequest req;
    req.object = &cube;
    req.res = {8, 8, 8};
    req.box = cube.bounds().expanded(1.0);  // voxel size 0.5: 2 x 2 x 2 ... interior voxels inside
    req.cube = 16;
    req.boundary = b;
    GlWorkerPool pool(gl::Backend::Egl, 1);
    const FieldBakeResult r = bakeField(pool, req);
    EXPECT_EQ(r.interiorVoxels, 64u);  // centres at +-0.25, +-0.75 on each axis
    const FieldVolume& f = r.field;
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const glm::vec4 v = f.voxels[f.index(x, y, z)];
          EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.w));
          const bool shell = x == 0 || y == 0 || z == 0 || x == 7 || y == 7 || z == 7;
          if (shell) {
            EXPECT_EQ(v.w, 0.0f);
          }
          const bool inside = x >= 2 && x <= 5 && y >= 2 && y <= 5 && z >= 2 && z <= 5;
          if (inside) {
            EXPECT_LT(v.w, 0.999f) << "interior voxel left fully occluded";
          }
        }
  }
}

}  // namespace
}  // namespace aof::bake
