// The baker and the whole chain on scenes/extreme (scripts/make_extreme_scenes.py): voxel
// centres on faces, edges and vertices, thin features, world scales 1e-3 .. 1e4, tiny and
// largest resolutions, broken meshes, mirrored nodes, nothing and everything occluded.
// Baked with the naive method at cubemap 16 on EGL (llvmpipe), so the whole file runs in
// well under a minute.  Figures printed here are the ones in docs/stability.md.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "apply/engine.h"
#include "apply/field_eval.h"
#include "bake_gl/bake_scene.h"
#include "base/decal.h"
#include "base/error.h"
#include "base/field.h"
#include "base/test_gltf.h"
#include "gbuffer/gbuffer_renderer.h"

namespace aof {
namespace {

const std::filesystem::path kExtreme = AOFIELD_SOURCE_DIR "/scenes/extreme";
constexpr int kCube = 16;

struct Baked {
  Scene scene;
  std::filesystem::path dir;
  FieldVolume field;
  bake::BakeSummary summary;
};

Baked bakeExtreme(const std::string& name, Boundary boundary = Boundary::Fade, int cube = kCube) {
  Baked b{Scene::load(kExtreme / (name + ".gltf")),
          std::filesystem::temp_directory_path() /
              ("aof_stability_" + name + "_" + std::to_string(::getpid())),
          {},
          {}};
  std::filesystem::remove_all(b.dir);
  bake::BakeOptions o;
  o.outDir = b.dir;
  o.cube = cube;
  o.backend = gl::Backend::Egl;
  o.method = bake::Method::Naive;
  o.boundary = boundary;
  b.summary = bake::bakeScene(b.scene, o);
  for (const auto& e : std::filesystem::directory_iterator(b.dir))
    if (e.path().string().ends_with(".aofield.exr")) b.field = readFieldExr(e.path());
  return b;
}

// Every voxel finite, A in [0, 1], the axis unit or zero.
void expectSane(const FieldVolume& f, const std::string& what) {
  ASSERT_EQ(f.voxels.size(), f.voxelCount()) << what;
  for (size_t i = 0; i < f.voxels.size(); ++i) {
    const glm::vec4& v = f.voxels[i];
    ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z))
        << what << " voxel " << i;
    ASSERT_TRUE(v.w >= 0.0f && v.w <= 1.0f) << what << " voxel " << i << " A " << v.w;
    const float len = glm::length(glm::vec3(v));
    ASSERT_TRUE(len < 1e-6f || std::abs(len - 1.0f) < 1e-3f)
        << what << " voxel " << i << " |axis| " << len;
  }
}

double maxADifference(const FieldVolume& a, const FieldVolume& b) {
  EXPECT_EQ(a.res, b.res);
  double worst = 0;
  for (size_t i = 0; i < a.voxels.size() && i < b.voxels.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(a.voxels[i].w - b.voxels[i].w)));
  return worst;
}

TEST(StabilityBake, VoxelCentresOnFacesEdgesVerticesAndInside) {
  // Centres at -2, -1, 0, 1, 2 on each axis around the box [-1, 1]^3: (0,0,0) inside, the
  // +-1 centres exactly on its faces, edges and vertices.  Each on-surface voxel must agree
  // with the same voxel for a box 1e-3 smaller or 1e-3 larger (one side or the other).
  const Baked on = bakeExtreme("closed_box", Boundary::None);
  const Baked in = bakeExtreme("closed_box_shrunk", Boundary::None);
  const Baked out = bakeExtreme("closed_box_grown", Boundary::None);
  expectSane(on.field, "closed_box");
  expectSane(in.field, "closed_box_shrunk");
  expectSane(out.field, "closed_box_grown");
  ASSERT_EQ(on.field.res, glm::ivec3(5));
  double worst = 0, worstClosedForm = 0;
  int onSurface = 0;
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x) {
        const glm::dvec3 c = on.field.voxelCenter(x, y, z);
        const int onAxes = (std::abs(std::abs(c.x) - 1) < 1e-9) +
                           (std::abs(std::abs(c.y) - 1) < 1e-9) +
                           (std::abs(std::abs(c.z) - 1) < 1e-9);
        if (onAxes == 0 || std::max({std::abs(c.x), std::abs(c.y), std::abs(c.z)}) > 1 + 1e-9)
          continue;
        ++onSurface;
        const size_t i = on.field.index(x, y, z);
        const double a = on.field.voxels[i].w;
        if (std::getenv("AOF_DEBUG"))
          std::printf("  (%g,%g,%g) on %.3f shrunk %.3f grown %.3f\n", c.x, c.y, c.z, a,
                      in.field.voxels[i].w, out.field.voxels[i].w);
        // On the surface the voxel counts as outside: the limit from outside, i.e. the box
        // shrunk by 1e-3, and the closed form: a face covers 1/2 of the sphere (A = 1), an
        // edge 1/4 (A = 0.5), a vertex 1/8 (A = 0.25).
        worst = std::max(worst, std::abs(a - in.field.voxels[i].w));
        worstClosedForm = std::max(worstClosedForm, std::abs(a - std::ldexp(1.0, 1 - onAxes)));
      }
  const glm::vec4 centre = on.field.voxels[on.field.index(2, 2, 2)];
  std::printf(
      "closed box: %d centres on faces/edges/vertices: worst |A - outside limit| %.4f, |A - closed "
      "form| "
      "%.4f; the centre voxel (inside, fixed up) A %.3f\n",
      onSurface, worst, worstClosedForm, centre.w);
  EXPECT_EQ(onSurface, 26);
  EXPECT_LT(worst, 0.02);
  EXPECT_LT(worstClosedForm, 0.02);
  EXPECT_LT(centre.w, 0.9);  // the interior voxel was fixed up, not left fully occluded
}

TEST(StabilityBake, BrokenMeshesBakeFiniteFields) {
  const Baked reference = bakeExtreme("closed_box", Boundary::None);
  for (const char* name : {"degenerate_box", "open_box", "nonmanifold"}) {
    const Baked b = bakeExtreme(name, Boundary::None);
    expectSane(b.field, name);
    std::printf("%s: max |A - closed box| %.4f\n", name, maxADifference(b.field, reference.field));
  }
  // Degenerate (zero-area, repeated-index) and duplicate triangles add nothing.
  EXPECT_LT(maxADifference(bakeExtreme("degenerate_box", Boundary::None).field, reference.field),
            1e-3);
  // Reversed winding everywhere: glTF's winding says where inside is, so the inverted box is
  // a room seen from outside.  Every voxel outside or on it matches the correct box; the one
  // inside is not fixed up (a room's inside is fully enclosed: A = 1).
  const Baked inverted = bakeExtreme("inverted_box", Boundary::None);
  expectSane(inverted.field, "inverted_box");
  const size_t inside = reference.field.index(2, 2, 2);
  double worst = 0;
  for (size_t i = 0; i < inverted.field.voxels.size(); ++i)
    if (i != inside)
      worst = std::max(worst, static_cast<double>(std::abs(inverted.field.voxels[i].w -
                                                           reference.field.voxels[i].w)));
  std::printf(
      "inverted_box: max |A - closed box| %.4f outside and on the box; inside A %.3f (closed box "
      "%.3f)\n",
      worst, inverted.field.voxels[inside].w, reference.field.voxels[inside].w);
  EXPECT_LT(worst, 0.02);
  EXPECT_GT(inverted.field.voxels[inside].w, 0.98f);
}

TEST(StabilityBake, MirroredNodeMatchesMirroredGeometry) {
  const Baked mirrored = bakeExtreme("mirrored", Boundary::None);
  const Baked reference = bakeExtreme("mirrored_reference", Boundary::None);
  expectSane(mirrored.field, "mirrored");
  const double d = maxADifference(mirrored.field, reference.field);
  double axis = 0;
  for (size_t i = 0; i < mirrored.field.voxels.size(); ++i)
    axis = std::max(axis, static_cast<double>(glm::length(glm::vec3(mirrored.field.voxels[i]) -
                                                          glm::vec3(reference.field.voxels[i]))));
  std::printf("mirrored node vs mirrored positions: max |dA| %.2e, max |d axis| %.2e\n", d, axis);
  EXPECT_LT(d, 1e-3);
  EXPECT_LT(axis, 1e-2);
}

TEST(StabilityBake, AnObjectThatOccludesNothingWithTheMaxRemap) {
  const Baked b = bakeExtreme("occludes_nothing", Boundary::Max);
  expectSane(b.field, "occludes_nothing");
  // Zero-area triangles only.  llvmpipe still rasterises the odd texel of a collinear
  // triangle (A 0.0016 at cube 16, under one centre texel's 0.0025): bounded, and the max
  // remap (A - m) / (1 - m) stays finite.
  const double texelA = (2.0 / kCube) * (2.0 / kCube) / (2 * std::numbers::pi);
  std::printf("occludes nothing: shell max A %.5f (one centre texel %.5f)\n", b.field.shellMaxA,
              texelA);
  EXPECT_LE(b.field.shellMaxA, texelA);
  for (const glm::vec4& v : b.field.voxels) EXPECT_LE(v.w, texelA);
}

TEST(StabilityBake, OneVoxelThickSingleVoxelLargestAndTooFine) {
  for (const char* name : {"slab_one_voxel", "single_voxel", "largest_res"})
    for (Boundary boundary : {Boundary::None, Boundary::Fade, Boundary::Max}) {
      const Baked b = bakeExtreme(name, boundary);
      expectSane(b.field, name);
      if (std::string(name) == "largest_res") {
        EXPECT_EQ(b.field.res, glm::ivec3(256, 2, 2));
      }
      // The whole chain: the field applied to a G-buffer of the scene stays in [0, 1].
      auto ctx = gl::createContext(gl::Backend::Egl);
      const GBuffer g = renderGBuffer(
          *ctx, b.scene, resolveCamera(b.scene, "eye=2,3,4;target=0,0,0;up=0,1,0;fov=60", 64, 36));
      const apply::FieldSet set = apply::loadFieldSet(b.scene, b.dir, apply::FieldFormat::Rgba8);
      auto engine = apply::makeReferenceEngine();
      engine->prepare(g, set, apply::ApplySettings{});
      const AoImage ao = engine->run();
      for (float v : ao.ao) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f) << name;
    }
  try {
    bakeExtreme("too_fine");
    FAIL() << "res 257 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
}

// Closed forms for thin features, per voxel centre c (the features are closed solids, but
// thinner than everything else; their sides are negligible).
double poleA(const glm::dvec3& c, double radius, double length, int axis) {  // solid angle / 2 pi
  glm::dvec3 off = c;
  off[axis] = 0;
  if (glm::length(off) < 5 * radius) return std::numeric_limits<double>::quiet_NaN();
  double omega = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    glm::dvec3 p(0.0);
    p[axis] = -0.5 * length + length * (k + 0.5) / n;
    const glm::dvec3 r = p - c;
    const double d = glm::length(r);
    const double sinPhi =
        glm::length(glm::cross(r / d, glm::dvec3(axis == 0, axis == 1, axis == 2)));
    omega += 2 * radius * sinPhi * (length / n) / (d * d);
  }
  return omega / (2 * std::numbers::pi);
}
double sheetA(const glm::dvec3& c, double half) {  // the square |x|, |z| <= half in y = 0
  double omega = 0;
  const int n = 400;
  const double h = 2 * half / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const glm::dvec3 r = glm::dvec3(-half + (i + 0.5) * h, 0, -half + (j + 0.5) * h) - c;
      const double d = glm::length(r);
      omega += std::abs(c.y) * h * h / (d * d * d);
    }
  return omega / (2 * std::numbers::pi);
}

struct ThinError {
  double mae = 0, max = 0, meanA = 0;
};
template <class F>
ThinError thinError(const FieldVolume& f, F expected) {
  ThinError e;
  int n = 0;
  for (int z = 1; z < f.res.z - 1; ++z)
    for (int y = 1; y < f.res.y - 1; ++y)
      for (int x = 1; x < f.res.x - 1; ++x) {
        const double a = f.voxels[f.index(x, y, z)].w, want = expected(f.voxelCenter(x, y, z));
        if (!std::isfinite(want)) continue;  // inside or touching the feature
        e.mae += std::abs(a - want);
        e.max = std::max(e.max, std::abs(a - want));
        e.meanA += want;
        ++n;
      }
  e.mae /= n;
  e.meanA /= n;
  return e;
}

TEST(StabilityBake, ThinFeaturesUndersampledErrorIsBounded) {
  // Pole radius 0.01 (voxel ~0.4, cubemap-16 texel ~0.12 rad: 0.02 rad wide at distance 1),
  // wire radius 0.003, sheet 0.004 thick.  Interior (non-shell) voxels, against closed forms.
  struct Case {
    const char* name;
    std::function<double(const glm::dvec3&)> expected;
    double maeBound;
  };
  const Case cases[] = {
      {"thin_pole", [](const glm::dvec3& c) { return poleA(c, 0.01, 2.0, 1); }, 0.01},
      {"thin_wire", [](const glm::dvec3& c) { return poleA(c, 0.003, 2.0, 0); }, 0.01},
      {"thin_sheet", [](const glm::dvec3& c) { return sheetA(c, 1.0); }, 0.03},
  };
  double previous = 0;
  for (const Case& k : cases)
    for (int cube : {16, 64}) {
      const Baked b = bakeExtreme(k.name, Boundary::None, cube);
      expectSane(b.field, k.name);
      const ThinError e = thinError(b.field, k.expected);
      std::printf("%s, cube %d: A MAE %.4f, max %.4f (mean closed-form A %.4f)\n", k.name, cube,
                  e.mae, e.max, e.meanA);
      EXPECT_LT(e.mae, k.maeBound) << k.name << " cube " << cube;
      if (cube == 16) {
        previous = e.mae;
      } else {
        EXPECT_LT(e.mae, previous) << k.name << ": a finer cubemap must reduce the error";
      }
    }
}

TEST(StabilityBake, WorldScalesFromMilliToTenThousand) {
  // The sphere over a plane at scale s (radius s, centre height 2s): the apply on the
  // rasterised G-buffer against r^2 h / d^3 on the ground within 2 radii of the axis.
  std::vector<std::pair<double, double>> errors;
  for (double s : {1e-3, 1e-1, 1.0, 1e2, 1e4}) {
    char name[32];
    std::snprintf(name, sizeof name, "scale_%g", s);
    const Baked b = bakeExtreme(name);
    expectSane(b.field, name);
    char cam[160];
    std::snprintf(cam, sizeof cam, "eye=0,%g,%g;target=0,0,0;up=0,1,0;fov=50", 7 * s, 5.5 * s);
    auto ctx = gl::createContext(gl::Backend::Egl);
    const GBuffer g = renderGBuffer(*ctx, b.scene, resolveCamera(b.scene, cam, 160, 96));
    const apply::FieldSet set = apply::loadFieldSet(b.scene, b.dir, apply::FieldFormat::Rgba8);
    auto engine = apply::makeReferenceEngine();
    engine->prepare(g, set, apply::ApplySettings{});
    const AoImage ao = engine->run();
    const glm::dvec3 centre(0, 2 * s, 0);
    const int ground = b.scene.findNode("Ground");
    double sum = 0;
    size_t n = 0;
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        const size_t i = g.index(x, y);
        ASSERT_TRUE(std::isfinite(ao.ao[i]) && ao.ao[i] >= 0 && ao.ao[i] <= 1) << name;
        if (g.objectId[i] != static_cast<uint32_t>(ground)) continue;
        const glm::dvec3 p = g.worldPoint(x, y);
        if (std::hypot(p.x, p.z) > 2 * s) continue;
        const double d = glm::length(centre - p);
        sum += std::abs(ao.ao[i] - (1 - s * s * (centre.y - p.y) / (d * d * d)));
        ++n;
      }
    ASSERT_GT(n, 200u) << name;
    errors.push_back({s, sum / n});
    std::printf("scale %g: ground MAE against r^2 h / d^3 %.4f over %zu pixels\n", s, sum / n, n);
  }
  const double atOne = errors[2].second;
  for (const auto& [s, e] : errors) {
    EXPECT_LT(e, 0.02) << "scale " << s;
    EXPECT_LT(std::abs(e - atOne), 0.003) << "scale " << s << " differs from scale 1";
  }
}

// A slab (2hx x h x 2hz, base on y = 0) with the decal `decal`, its node at `x` along X.
std::vector<unsigned char> decalSlabGlb(double x, float hx, const test_gltf::json& decal) {
  const float h = 0.08f, hz = 0.4f;
  std::vector<float> pos;
  for (float z : {-hz, hz})
    for (float y : {0.0f, h})
      for (float px : {-hx, hx}) pos.insert(pos.end(), {px, y, z});
  const std::vector<uint16_t> quads = {0, 2, 6, 4, 1, 5, 7, 3, 0, 4, 5, 1,
                                       2, 3, 7, 6, 0, 1, 3, 2, 4, 6, 7, 5};
  std::vector<uint16_t> idx;
  for (size_t q = 0; q < quads.size(); q += 4)
    idx.insert(idx.end(),
               {quads[q], quads[q + 1], quads[q + 2], quads[q], quads[q + 2], quads[q + 3]});
  using test_gltf::json;
  std::vector<unsigned char> bin;
  json views = json::array();
  test_gltf::appendView(bin, views, pos.data(), pos.size() * sizeof(float));
  test_gltf::appendView(bin, views, idx.data(), idx.size() * sizeof(uint16_t));
  const json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes",
       {{{"name", "Mat"},
         {"mesh", 0},
         {"translation", {x, 0.0, 0.0}},
         {"extras", {{"aodecal", decal}}}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 8},
         {"type", "VEC3"},
         {"min", {-hx, 0, -hz}},
         {"max", {hx, h, hz}}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", idx.size()}, {"type", "SCALAR"}}}},
      {"bufferViews", views},
      {"buffers", {{{"byteLength", bin.size()}}}}};
  return test_gltf::glb(doc, bin);
}

// The decal `scene` bakes to (node Mat) with `method`, read back from its lossless file.
DecalImage bakeDecalImage(const Scene& scene, const std::string& method) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("aof_stability_decal_" + method + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  bake::BakeOptions o;
  o.outDir = dir;
  o.backend = gl::Backend::Egl;
  o.decalMethod = *bake::parseDecalMethod(method);
  bake::bakeScene(scene, o);
  DecalImage d = readDecalExr(dir / "Mat.aodecal.exr");
  std::filesystem::remove_all(dir);
  return d;
}

// Moving an object, or one of its faces, by a tenth of a millimetre changes its decal by as
// little (the slab's edges here fall between texel centres; ASymmetricObjectGivesASymmetricDecal
// covers edges on them).
TEST(StabilityBake, ADecalBarelyChangesWhenItsObjectMovesATenthOfAMillimetre) {
  for (const char* method : {"heightfield", "raycast"}) {
    std::vector<DecalImage> images;
    const std::pair<double, float> cases[] = {{0.0, 0.6f},    {1e-4, 0.6f},   {0.37, 0.6f},
                                              {0.0, 0.6001f}, {0.0, 0.5999f}, {0.0, 0.60001f}};
    for (const auto& [x, hx] : cases) {
      const Scene scene = test_gltf::load(
          decalSlabGlb(x, hx, {{"res", {32, 24}}, {"plane", {0, 1, 0, 0}}, {"height", 0.3}}));
      images.push_back(bakeDecalImage(scene, method));
    }
    for (size_t k = 1; k < images.size(); ++k) {
      ASSERT_EQ(images[k].layers.size(), images[0].layers.size());
      double worst = 0;
      for (size_t i = 0; i < images[0].layers.size(); ++i)
        for (int c = 0; c < 4; ++c)
          worst =
              std::max(worst, double(std::abs(images[k].layers[i][c] - images[0].layers[i][c])));
      std::printf("%s: shift %zu: largest change %.4f\n", method, k, worst);
      EXPECT_LT(worst, 0.02) << method << " shift " << k;
    }
  }
}

// A slab symmetric about its centre gives a decal symmetric about the rectangle's centre,
// even where texel centres fall exactly on the slab's edges (res 9 x 7, padding 0.3: the
// edges lie at 1.5 texels from each side), on every method.
TEST(StabilityBake, ASymmetricObjectGivesASymmetricDecal) {
  for (const char* method : {"heightfield", "raycast"}) {
    for (const test_gltf::json& decal :
         {test_gltf::json{
              {"res", {9, 7}}, {"plane", {0, 1, 0, 0}}, {"height", 0.3}, {"padding", 0.3}},
          test_gltf::json{{"res", {32, 24}}, {"plane", {0, 1, 0, 0}}, {"height", 0.3}}}) {
      const DecalImage d = bakeDecalImage(test_gltf::load(decalSlabGlb(0.0, 0.6f, decal)), method);
      double worst = 0;
      for (int y = 0; y < d.res.y; ++y)
        for (int x = 0; x < d.res.x; ++x)
          for (int c = 0; c < 4; ++c) {
            const float a = d.layers[d.index(x, y)][c];
            worst = std::max({worst, double(std::abs(a - d.layers[d.index(d.res.x - 1 - x, y)][c])),
                              double(std::abs(a - d.layers[d.index(x, d.res.y - 1 - y)][c]))});
          }
      std::printf("%s %dx%d: largest asymmetry %.4f\n", method, d.res.x, d.res.y, worst);
      // The ray pattern turns with each texel: mirrored texels differ by its noise.
      EXPECT_LT(worst, std::string(method) == "raycast" ? 0.06 : 0.02)
          << method << " " << decal.dump();
    }
  }
}

}  // namespace
}  // namespace aof
