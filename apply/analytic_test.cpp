// The apply against closed forms on the sphere over a plane: a sphere of radius r centred at
// height h occludes a ground point at distance d from its centre by r^2 h / d^3.  An ideal
// field (exact cones at the voxel centres) isolates the apply's own error; a baked field
// adds the bake's.
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "apply/engine.h"
#include "apply/field_eval.h"
#include "bake_gl/bake_scene.h"
#include "bake_gl/field_fixup.h"
#include "measure/sphere_plane_gbuffer.h"

namespace aof::apply {
namespace {

const measure::SpherePlane kShapes;

FieldVolume idealSphereField(int res, double padding, Boundary boundary) {
  FieldVolume f;
  f.res = glm::ivec3(res);
  f.box = Box{kShapes.centre - kShapes.radius, kShapes.centre + kShapes.radius}.expanded(padding);
  f.boundary = boundary;
  f.voxels.resize(f.voxelCount());
  for (int z = 0; z < res; ++z)
    for (int y = 0; y < res; ++y)
      for (int x = 0; x < res; ++x) {
        const glm::dvec3 c = f.voxelCenter(x, y, z);
        const glm::dvec3 toCentre = kShapes.centre - c;
        const double d = glm::length(toCentre);
        const double s = std::min(1.0, kShapes.radius / d);
        f.voxels[f.index(x, y, z)] =
            glm::vec4(glm::vec3(toCentre / d), static_cast<float>(1 - std::sqrt(1 - s * s)));
      }
  bake::applyBoundary(f);
  return f;
}

FieldInstance instanceOf(const FieldVolume& v) {
  FieldInstance f;
  f.node = "Sphere";
  f.nodeIndex = static_cast<int>(kShapes.sphereNode);
  f.box = v.box;
  f.res = v.res;
  f.rgba8 = toRuntime(v);
  f.isSelf = {1, 0};
  return f;
}

GBuffer groundView() {
  Camera cam;
  cam.width = 200;
  cam.height = 120;
  cam.yfov = 0.9;
  cam.cameraToWorld =
      glm::inverse(glm::lookAt(glm::dvec3(0, 7, 5.5), glm::dvec3(0, 0, 0), glm::dvec3(0, 1, 0)));
  return measure::sphereOverPlaneGBuffer(cam, kShapes);
}

// Mean absolute error on the ground pixels near the sphere: within 2 radii of its axis,
// clear of the box's outer half voxel where any finite box must fade to zero.
double groundError(const FieldSet& set, const GBuffer& g, const ApplySettings& s) {
  auto engine = makeReferenceEngine();
  engine->prepare(g, set, s);
  const AoImage ao = engine->run();
  const Box& box = set.fields[0].box;
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x) {
      const size_t i = g.index(x, y);
      if (g.objectId[i] != kShapes.groundNode) continue;
      const glm::dvec3 p = g.worldPoint(x, y);
      if (std::hypot(p.x, p.z) > 2.0 * kShapes.radius || std::abs(p.x) > box.max.x) continue;
      sum += std::abs(ao.ao[i] - (1.0 - kShapes.groundOcclusion(p)));
      ++n;
    }
  EXPECT_GT(n, 1000u);
  return sum / n;
}

TEST(Analytic, IdealFieldCapErrorWithAndWithoutOffset) {
  const GBuffer g = groundView();
  FieldSet set;
  set.fields.push_back(instanceOf(idealSphereField(16, 2.0, Boundary::Fade)));
  ApplySettings s;
  s.model = OcclusionModel::Cap;
  s.normalOffset = 0.0;
  const double plain = groundError(set, g, s);
  s.normalOffset = 0.5;
  s.offsetScope = OffsetScope::All;
  const double offsetEverywhere = groundError(set, g, s);
  s.offsetScope = OffsetScope::Self;
  const double offsetSelfOnly = groundError(set, g, s);
  std::printf(
      "ideal field, cap, fade: ground MAE %.4f without offset, %.4f with a 0.5-voxel offset on all "
      "pixels, %.4f with it on the field's own pixels only\n",
      plain, offsetEverywhere, offsetSelfOnly);
  EXPECT_LT(plain, 0.004);
  EXPECT_GT(offsetEverywhere, 2 * plain);   // the talk's offset biases other receivers
  EXPECT_DOUBLE_EQ(offsetSelfOnly, plain);  // and the self-only rule removes that bias
}

TEST(Analytic, IdealFieldFadeBeatsTheMaxRemap) {
  const GBuffer g = groundView();
  ApplySettings s;
  s.normalOffset = 0.0;
  FieldSet fade, remap;
  fade.fields.push_back(instanceOf(idealSphereField(16, 2.0, Boundary::Fade)));
  remap.fields.push_back(instanceOf(idealSphereField(16, 2.0, Boundary::Max)));
  const double fadeError = groundError(fade, g, s), maxError = groundError(remap, g, s);
  std::printf("ideal field, cap: ground MAE %.4f with the shell fade, %.4f with the max remap\n",
              fadeError, maxError);
  EXPECT_LT(fadeError, 0.004);
  EXPECT_GT(maxError, 5 * fadeError);
}

TEST(Analytic, ConeModelUnderestimatesSmallCaps) {
  const GBuffer g = groundView();
  FieldSet set;
  set.fields.push_back(instanceOf(idealSphereField(16, 2.0, Boundary::Fade)));
  ApplySettings s;
  s.normalOffset = 0.0;
  s.model = OcclusionModel::Cone;
  const double cone = groundError(set, g, s);
  s.model = OcclusionModel::Cap;
  const double cap = groundError(set, g, s);
  std::printf("ideal field: ground MAE cone %.4f, cap %.4f\n", cone, cap);
  EXPECT_GT(cone, 3 * cap);
}

TEST(Analytic, BakedFieldCapWithin002OfTheClosedForm) {
  const Scene scene = Scene::load(AOFIELD_SOURCE_DIR "/scenes/sphere_plane/sphere_plane.gltf");
  const auto dir = std::filesystem::temp_directory_path() /
                   ("aof_analytic_sphere_" + std::to_string(::getpid()));
  bake::BakeOptions o;
  o.outDir = dir;
  o.backend = gl::Backend::Egl;
  bake::bakeScene(scene, o);  // the scene's own res 16, padding 2, cube 32
  const FieldSet set = loadFieldSet(scene, dir, FieldFormat::Rgba8);
  ApplySettings s;
  const double cap = groundError(set, groundView(), s);
  s.model = OcclusionModel::Cone;
  const double cone = groundError(set, groundView(), s);
  std::printf("baked field (res 16, cube 32): ground MAE cap %.4f, cone %.4f\n", cap, cone);
  EXPECT_LT(cap, 0.02);
}

}  // namespace
}  // namespace aof::apply
