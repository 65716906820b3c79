// The GL engine against the reference engine, on baked fields and rasterised G-buffers.
#include <unistd.h>

#include <gtest/gtest.h>

#include "apply/engine.h"
#include "apply/field_eval.h"
#include "bake_gl/bake_scene.h"
#include "base/camera.h"
#include "gbuffer/gbuffer_renderer.h"

namespace aof::apply {
namespace {

const std::string kScenes = AOFIELD_SOURCE_DIR "/scenes/";

struct Baked {
  Scene scene;
  std::filesystem::path fields;
};

Baked bake(const std::string& scenePath, const std::string& name, glm::ivec3 res, int cube) {
  Baked b{Scene::load(scenePath), std::filesystem::temp_directory_path() /
                                      ("aof_engines_" + name + "_" + std::to_string(::getpid()))};
  bake::BakeOptions o;
  o.outDir = b.fields;
  o.res = res;
  o.cube = cube;
  o.backend = gl::Backend::Egl;
  bake::bakeScene(b.scene, o);
  return b;
}

double maxDifference(const AoImage& a, const AoImage& b, size_t* compared) {
  double worst = 0;
  *compared = 0;
  for (size_t i = 0; i < a.ao.size(); ++i) {
    EXPECT_EQ(a.valid[i], b.valid[i]);
    if (a.valid[i] < 0.5f) continue;
    ++*compared;
    worst = std::max(worst, static_cast<double>(std::abs(a.ao[i] - b.ao[i])));
  }
  return worst;
}

void expectEnginesAgree(const Baked& b, const std::string& camera, const ApplySettings& s) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  const GBuffer g = renderGBuffer(*ctx, b.scene, resolveCamera(b.scene, camera, 240, 135));
  const FieldSet fields = loadFieldSet(b.scene, b.fields, s.format);
  auto reference = makeReferenceEngine();
  reference->prepare(g, fields, s);
  const AoImage r = reference->run();
  auto glEngine = makeGlEngine(*ctx);
  glEngine->prepare(g, fields, s);
  const AoImage q = glEngine->run();
  size_t compared = 0;
  const double worst = maxDifference(r, q, &compared);
  EXPECT_GT(compared, 1000u);
  // Fields: both engines read the same bytes.  Decals: GL decodes the DXT5 blocks itself,
  // and Mesa's decoder and libsquish's differ by up to 1/255 per channel (the contract's 2/255).
  const double tolerance = fields.decals.empty() ? 1.0 / 255 : 2.0 / 255;
  EXPECT_LE(worst, tolerance) << "model " << toString(s.model) << " format " << toString(s.format);
  double occluded = 0;
  for (size_t i = 0; i < r.ao.size(); ++i) occluded += r.valid[i] > 0.5f && r.ao[i] < 0.99f;
  EXPECT_GT(occluded, 100) << "the test image shows almost no occlusion";
}

TEST(Engines, GlMatchesReferenceOnSpherePlane) {
  const Baked b = bake(kScenes + "sphere_plane/sphere_plane.gltf", "sphere", {12, 12, 12}, 16);
  for (OcclusionModel m : {OcclusionModel::Cap, OcclusionModel::Cone})
    for (FieldFormat f : {FieldFormat::Rgba8, FieldFormat::Float}) {
      ApplySettings s;
      s.model = m;
      s.format = f;
      expectEnginesAgree(b, "0", s);
    }
}

TEST(Engines, GlMatchesReferenceOnTheStreetWithOffsets) {
  const Baked b = bake(kScenes + "street/street.gltf", "street", {8, 8, 8}, 8);
  ApplySettings s;
  s.normalOffset = 0.5;
  s.offsetScope = OffsetScope::All;
  expectEnginesAgree(b, "StreetView", s);
  s.offsetScope = OffsetScope::Self;
  expectEnginesAgree(b, "Overview", s);
}

}  // namespace
}  // namespace aof::apply
