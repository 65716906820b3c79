// Decals against ray-traced truth on flat objects lying on a plane, against a field of the
// same memory, across engines, and the two artifacts the talk names (halos, soft own edges).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apply/decal_eval.h"
#include "apply/engine.h"
#include "bake_gl/bake_scene.h"
#include "base/camera.h"
#include "gbuffer/gbuffer_renderer.h"
#include "measure/truth.h"

namespace aof::apply {
namespace {

const std::string kScenes = AOFIELD_SOURCE_DIR "/scenes/";

struct View {
  Scene scene;
  GBuffer gbuffer;
  AoImage truth;
};

View view(const Scene& scene, const std::string& camera, int rays) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  View v{scene, renderGBuffer(*ctx, scene, resolveCamera(scene, camera, 320, 180)), {}};
  measure::TruthOptions t;
  t.rays = rays;
  v.truth = measure::computeTruth(scene, v.gbuffer, t);
  return v;
}

std::filesystem::path bakeInto(const Scene& scene, const std::string& name,
                               const bake::BakeOptions& base = {}) {
  bake::BakeOptions o = base;
  o.outDir = std::filesystem::temp_directory_path() /
             ("aof_decal_" + name + "_" + std::to_string(::getpid()));  // ctest -j: one per process
  o.backend = gl::Backend::Egl;
  o.threads = 2;
  bake::bakeScene(scene, o);
  return o.outDir;
}

AoImage applyWith(Engine& engine, const View& v, const FieldSet& set, const ApplySettings& s = {}) {
  engine.prepare(v.gbuffer, set, s);
  return engine.run();
}

AoImage reference(const View& v, const FieldSet& set, const ApplySettings& s = {}) {
  auto e = makeReferenceEngine();
  return applyWith(*e, v, set, s);
}

struct PixelError {
  double mae = 0, max = 0;
  size_t count = 0;
};

// |AO - truth| over the pixels `keep` selects.
template <class Keep>
PixelError errorOn(const View& v, const AoImage& ao, Keep keep) {
  PixelError e;
  for (int y = 0; y < v.gbuffer.height(); ++y)
    for (int x = 0; x < v.gbuffer.width(); ++x) {
      const size_t i = v.gbuffer.index(x, y);
      if (ao.valid[i] < 0.5f || v.truth.valid[i] < 0.5f || !keep(i, v.gbuffer.worldPoint(x, y)))
        continue;
      const double d = std::abs(ao.ao[i] - v.truth.ao[i]);
      e.mae += d;
      e.max = std::max(e.max, d);
      ++e.count;
    }
  if (e.count) e.mae /= e.count;
  return e;
}

// The ground around the object, inside the decal's rectangle.
auto groundNear(const View& v, const DecalInstance& d) {
  const uint32_t ground = static_cast<uint32_t>(v.scene.findNode("Ground"));
  return [&v, &d, ground](size_t i, const glm::dvec3& p) {
    const glm::dvec3 q = glm::dvec3(d.decalFromWorld * glm::dvec4(p, 1.0));
    return v.gbuffer.objectId[i] == ground && q.x > 0 && q.x < 1 && q.y > 0 && q.y < 1;
  };
}

// The scene with the decal node's extras.aodecal replaced by an extras.aofield.
Scene withFieldInstead(const std::string& path, const std::string& node, glm::ivec3 res,
                       double padding) {
  std::ifstream in(path);
  nlohmann::json doc = nlohmann::json::parse(in);
  for (auto& n : doc["nodes"])
    if (n.value("name", "") == node)
      n["extras"] = {{"aofield", {{"res", {res.x, res.y, res.z}}, {"padding", padding}}}};
  const std::string text = doc.dump();
  return Scene::loadFromMemory(std::as_bytes(std::span(text.data(), text.size())), path,
                               std::filesystem::path(path).parent_path());
}

TEST(Decal, DiscOnAPlaneMatchesTruthAndBeatsAFieldOfTheSameMemory) {
  const std::string path = kScenes + "disc_plane/disc_plane.gltf";
  const Scene scene = Scene::load(path);
  const View v = view(scene, "Camera", 1024);
  const FieldSet decal = loadFieldSet(scene, bakeInto(scene, "disc"), FieldFormat::Rgba8);
  ASSERT_EQ(decal.decals.size(), 1u);
  const PixelError e = errorOn(v, reference(v, decal), groundNear(v, decal.decals[0]));

  // 16 KiB of DXT5 against a field of at most as many RGBA8 bytes over the same margin.
  const Scene asField = withFieldInstead(path, "Disc", {24, 7, 24}, 0.5);
  const FieldSet field =
      loadFieldSet(asField, bakeInto(asField, "disc_as_field"), FieldFormat::Rgba8);
  ASSERT_EQ(field.fields.size(), 1u);
  ASSERT_LE(field.fields[0].bytes, decal.decals[0].bytes);
  const PixelError f = errorOn(v, reference(v, field), groundNear(v, decal.decals[0]));
  std::printf(
      "disc on a plane, ground under the decal (%zu px): decal %zu B MAE %.4f max %.4f; field %zu "
      "B MAE %.4f max %.4f\n",
      e.count, decal.decals[0].bytes, e.mae, e.max, field.fields[0].bytes, f.mae, f.max);
  EXPECT_GT(e.count, 5000u);
  EXPECT_LT(e.mae, 0.006);
  EXPECT_LT(e.mae, 0.5 * f.mae);
}

TEST(Decal, HeightFieldIntegrationAgreesWithRaysAgainstTheObject) {
  const Scene scene = Scene::load(kScenes + "slab_plane/slab_plane.gltf");
  const View v = view(scene, "Camera", 1024);
  bake::BakeOptions o;
  const FieldSet integrated =
      loadFieldSet(scene, bakeInto(scene, "slab_hf", o), FieldFormat::Float);
  o.decalMethod = bake::DecalMethod::Raycast;
  o.decalRays = 1024;
  const FieldSet traced = loadFieldSet(scene, bakeInto(scene, "slab_rays", o), FieldFormat::Float);
  const auto near = groundNear(v, integrated.decals[0]);
  const PixelError hf = errorOn(v, reference(v, integrated), near),
                   rays = errorOn(v, reference(v, traced), near);
  std::printf(
      "slab on a plane, float layers: heightfield MAE %.4f max %.4f, raycast (1024 rays) MAE %.4f "
      "max %.4f\n",
      hf.mae, hf.max, rays.mae, rays.max);
  EXPECT_LT(hf.mae, 0.008);
  EXPECT_LT(rays.mae, 0.008);
}

// The halo: texels whose layer point is inside the object read fully occluded and bleed onto
// the ground along the outline.  Filling them from outside removes it.
TEST(Decal, InteriorFillRemovesTheHaloAroundHeightChanges) {
  const Scene scene = Scene::load(kScenes + "slab_plane/slab_plane.gltf");
  const View v = view(scene, "Camera", 1024);
  bake::BakeOptions o;
  const FieldSet filled = loadFieldSet(scene, bakeInto(scene, "slab_fill", o), FieldFormat::Rgba8);
  o.decalFillInterior = false;
  const FieldSet kept = loadFieldSet(scene, bakeInto(scene, "slab_keep", o), FieldFormat::Rgba8);
  // The ground within two decal texels of the slab's outline (the slab spans |x| < 0.8, |z| < 0.4).
  const DecalInstance& d = filled.decals[0];
  const double texel = glm::length(glm::dvec3(d.worldFromDecal[0])) / d.res.x;
  const uint32_t ground = static_cast<uint32_t>(scene.findNode("Ground"));
  const auto ring = [&](size_t i, const glm::dvec3& p) {
    const double out = std::max(std::abs(p.x) - 0.8, std::abs(p.z) - 0.4);
    return v.gbuffer.objectId[i] == ground && out > 0 && out < 2 * texel;
  };
  const PixelError after = errorOn(v, reference(v, filled), ring),
                   before = errorOn(v, reference(v, kept), ring);
  std::printf("halo ring (%zu px): MAE %.4f with the raw interior, %.4f filled\n", after.count,
              before.mae, after.mae);
  EXPECT_GT(after.count, 200u);
  EXPECT_LT(after.mae, 0.5 * before.mae);
}

// The object's own sides: a decal sampled there reads the ground's occlusion next to the
// object (the layers know nothing of the object's own surface), softening its edges.
TEST(Decal, OwnSurfacesStaySharpWhenTheDecalSkipsThem) {
  const Scene scene = Scene::load(kScenes + "slab_plane/slab_plane.gltf");
  const View v = view(scene, "Camera", 1024);
  const FieldSet set = loadFieldSet(scene, bakeInto(scene, "slab_self"), FieldFormat::Rgba8);
  const uint32_t slab = static_cast<uint32_t>(scene.findNode("Slab"));
  const auto own = [&](size_t i, const glm::dvec3&) { return v.gbuffer.objectId[i] == slab; };
  ApplySettings s;
  const PixelError skip = errorOn(v, reference(v, set, s), own);
  s.decalOnSelf = true;
  const PixelError apply = errorOn(v, reference(v, set, s), own);
  std::printf("slab's own surfaces (%zu px): MAE %.4f with the decal on them, %.4f skipping them\n",
              skip.count, apply.mae, skip.mae);
  EXPECT_GT(skip.count, 1000u);
  EXPECT_LT(skip.mae, apply.mae);
}

TEST(Decal, GlEngineMatchesTheReferenceWithin2Over255) {
  for (const char* name : {"disc_plane", "slab_plane"}) {
    const Scene scene = Scene::load(kScenes + name + "/" + name + ".gltf");
    const std::filesystem::path dir = bakeInto(scene, std::string("engines_") + name);
    for (gl::Backend backend : {gl::Backend::Egl, gl::Backend::OSMesa})
      for (FieldFormat format : {FieldFormat::Rgba8, FieldFormat::Float}) {
        auto ctx = gl::createContext(backend);
        const GBuffer g = renderGBuffer(*ctx, scene, resolveCamera(scene, "Camera", 240, 135));
        const FieldSet set = loadFieldSet(scene, dir, format);
        ApplySettings s;
        s.format = format;
        auto ref = makeReferenceEngine();
        ref->prepare(g, set, s);
        const AoImage r = ref->run();
        auto glEngine = makeGlEngine(*ctx);
        glEngine->prepare(g, set, s);
        const AoImage q = glEngine->run();
        double worst = 0;
        size_t occluded = 0;
        for (size_t i = 0; i < r.ao.size(); ++i) {
          ASSERT_EQ(r.valid[i], q.valid[i]);
          worst = std::max(worst, static_cast<double>(std::abs(r.ao[i] - q.ao[i])));
          occluded += r.ao[i] < 0.99f;
        }
        EXPECT_LE(worst, 2.0 / 255)
            << name << " " << gl::toString(backend) << " " << toString(format);
        EXPECT_GT(occluded, 200u) << name;
      }
  }
}

TEST(Decal, LayersInterpolateAndFadeBelowThePlane) {
  const glm::dvec4 layers(0.8, 0.4, 0.2, 0.1);
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, 0.0), 0.8);
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, 0.125), 0.6);
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, 0.75), 0.1);
  EXPECT_NEAR(layerOcclusion(layers, 0.875), 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, 1.0), 0.0);  // continuous with nothing above the region
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, 1.01), 0.0);
  EXPECT_NEAR(layerOcclusion(layers, -kDecalBelow / 2), 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, -kDecalBelow), 0.0);
  EXPECT_DOUBLE_EQ(layerOcclusion(layers, std::nan("")), 0.0);
}

}  // namespace
}  // namespace aof::apply
