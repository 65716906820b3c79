#include "measure/truth.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "base/camera.h"
#include "base/error.h"
#include "base/shapes.h"
#include "measure/polygon_occlusion.h"
#include "measure/sphere_plane_gbuffer.h"

namespace aof::measure {
namespace {

// scenes/sphere_plane seen from above, its G-buffer computed in closed form.
struct SpherePlaneCase {
  Scene scene;
  SpherePlane shapes;
  GBuffer gbuffer;
  std::vector<size_t> ground, sphere;  // pixel indices by object
};

const SpherePlaneCase& spherePlane() {
  static const SpherePlaneCase c = [] {
    SpherePlaneCase s;
    s.scene = Scene::load(AOFIELD_SOURCE_DIR "/scenes/sphere_plane/sphere_plane.gltf");
    s.shapes.sphereNode = static_cast<uint32_t>(s.scene.findNode("Sphere"));
    s.shapes.groundNode = static_cast<uint32_t>(s.scene.findNode("Ground"));
    const Camera camera = resolveCamera(s.scene, "eye=0,6,6;target=0,0,0;up=0,1,0;fov=50", 160, 90);
    s.gbuffer = sphereOverPlaneGBuffer(camera, s.shapes);
    for (size_t i = 0; i < s.gbuffer.pixels(); ++i) {
      if (s.gbuffer.objectId[i] == s.shapes.groundNode) s.ground.push_back(i);
      if (s.gbuffer.objectId[i] == s.shapes.sphereNode) s.sphere.push_back(i);
    }
    return s;
  }();
  return c;
}

glm::dvec3 pointOf(const GBuffer& g, size_t i) {
  return g.worldPoint(static_cast<int>(i % g.width()), static_cast<int>(i / g.width()));
}

AoImage truth(int rays, TruthOptions::Occluders occluders = TruthOptions::Occluders::Baked,
              uint64_t seed = 1, int threads = 0) {
  TruthOptions o;
  o.rays = rays;
  o.occluders = occluders;
  o.seed = seed;
  o.threads = threads;
  return computeTruth(spherePlane().scene, spherePlane().gbuffer, o);
}

// Error of the truth's occlusion against the closed form on the ground pixels.
struct GroundErrors {
  double mae = 0, rms = 0, within3Sigma = 0;
  double meanSigma = 0;           // of the binomial standard error of the exact occlusion
  double meanReportedStdErr = 0;  // over the pixels with exact occlusion >= occludedAtLeast
};

GroundErrors groundErrors(const AoImage& t, int rays, double occludedAtLeast = 0.1) {
  const SpherePlaneCase& c = spherePlane();
  GroundErrors e;
  size_t occludedPixels = 0;
  for (size_t i : c.ground) {
    const double exact = c.shapes.groundOcclusion(pointOf(c.gbuffer, i));
    const double err = (1.0 - t.ao[i]) - exact;
    // What independent samples would give; the stratified ones do better.
    const double sigma = std::sqrt(exact * (1 - exact) / rays);
    e.mae += std::abs(err);
    e.rms += err * err;
    e.meanSigma += sigma;
    e.within3Sigma += std::abs(err) <= 3 * sigma;
    if (exact >= occludedAtLeast) {
      e.meanReportedStdErr += t.stdErr[i];
      ++occludedPixels;
    }
  }
  const double n = static_cast<double>(c.ground.size());
  e.mae /= n;
  e.rms = std::sqrt(e.rms / n);
  e.meanSigma /= n;
  e.within3Sigma /= n;
  e.meanReportedStdErr /= static_cast<double>(occludedPixels);
  return e;
}

// The largest error of the 128 x 64 tessellation against the exact sphere on these pixels
// (TessellatedSphereBiasIsTiny measures 1.3e-4).
constexpr double kTessellationBias = 2e-4;

TruthOptions occluding(TruthOptions::Occluders occluders, std::vector<std::string> objects = {}) {
  TruthOptions o;
  o.occluders = occluders;
  o.objects = std::move(objects);
  return o;
}

TEST(Truth, BakedOccludersAreTheFieldNodes) {
  const Scene& s = spherePlane().scene;
  EXPECT_EQ(occluderGeometry(s, occluding(TruthOptions::Occluders::Baked)).triangleCount(), 16128u);
  EXPECT_EQ(occluderGeometry(s, occluding(TruthOptions::Occluders::All)).triangleCount(), 16130u);
  EXPECT_FALSE(bakedOccludersUndeclared(s, occluding(TruthOptions::Occluders::Baked)));
}

TEST(Truth, NamedObjectsAreTheBakedOccluders) {
  const Scene& s = spherePlane().scene;
  // As `aofield bake --object Ground` bakes the ground alone, so the truth it is measured
  // against holds the ground alone.
  EXPECT_EQ(
      occluderGeometry(s, occluding(TruthOptions::Occluders::Baked, {"Ground"})).triangleCount(),
      2u);
  EXPECT_EQ(occluderGeometry(s, occluding(TruthOptions::Occluders::Baked, {"Ground", "Sphere"}))
                .triangleCount(),
            16130u);
  EXPECT_THROW(occluderGeometry(s, occluding(TruthOptions::Occluders::Baked, {"Lamp"})), Error);
}

TEST(Truth, ASceneDeclaringNoFieldIsOccludedByEveryMesh) {
  // The sphere and plane with their extras taken out: `baked` would select nothing and give
  // AO 1 everywhere, so every mesh occludes, as with `all`.
  std::FILE* f = std::fopen(AOFIELD_SOURCE_DIR "/scenes/sphere_plane/sphere_plane.gltf", "rb");
  ASSERT_NE(f, nullptr);
  std::string text;
  for (int ch; (ch = std::fgetc(f)) != EOF;) text.push_back(static_cast<char>(ch));
  std::fclose(f);
  const size_t at = text.find("\"extras\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find('}', text.find('}', at) + 1) + 1 - at, "\"plain\": {}");
  ASSERT_EQ(text.find("aofield\""), std::string::npos);
  const Scene plain = Scene::loadFromMemory(std::as_bytes(std::span(text.data(), text.size())),
                                            "sphere_plane, no extras");
  const TruthOptions baked = occluding(TruthOptions::Occluders::Baked);
  EXPECT_TRUE(bakedOccludersUndeclared(plain, baked));
  EXPECT_EQ(occluderGeometry(plain, baked).triangleCount(), 16130u);
  TruthOptions o = baked;
  o.rays = 64;
  const AoImage t = computeTruth(plain, spherePlane().gbuffer, o);
  double occluded = 0;
  for (size_t i : spherePlane().ground) occluded += 1.0 - t.ao[i];
  EXPECT_GT(occluded / static_cast<double>(spherePlane().ground.size()), 0.01);
}

TEST(Truth, GroundUnderSphereMatchesClosedForm) {
  const SpherePlaneCase& c = spherePlane();
  ASSERT_GT(c.ground.size(), 10000u);
  ASSERT_GT(c.sphere.size(), 300u);
  const auto start = std::chrono::steady_clock::now();
  const AoImage t = truth(256);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const GroundErrors e = groundErrors(t, 256);
  std::printf(
      "256 rays: %zu ground pixels, MAE %.3g, RMS %.3g, mean binomial sigma %.3g, within 3 sigma "
      "%.4f; "
      "%.2f M rays/s\n",
      c.ground.size(), e.mae, e.rms, e.meanSigma, e.within3Sigma,
      static_cast<double>(c.ground.size() + c.sphere.size()) * 256 / seconds * 1e-6);
  EXPECT_GE(e.within3Sigma, 0.99);
  // Independent samples would give E|error| = sqrt(2 / pi) sigma per pixel.
  EXPECT_LT(e.mae, std::sqrt(2.0 / std::numbers::pi) * e.meanSigma + kTessellationBias)
      << e.meanSigma;
  EXPECT_LT(e.rms, e.meanSigma);
  for (size_t i : c.ground) ASSERT_EQ(t.valid[i], 1.0f);
}

TEST(Truth, TessellatedSphereBiasIsTiny) {
  // The 128 x 64 UV sphere is inscribed in the exact one, so it occludes slightly less.
  // Exact occlusion of the polyhedron (Lambert's formula per front-facing triangle) against
  // r^2 h / d^3 on every 13th ground pixel.
  const SpherePlaneCase& c = spherePlane();
  const TriangleMesh sphere = occluderGeometry(c.scene, occluding(TruthOptions::Occluders::Baked));
  double minRel = 1, maxRel = -1, sumBias = 0, maxAbs = 0;
  int n = 0;
  for (size_t k = 0; k < c.ground.size(); k += 13, ++n) {
    const glm::dvec3 p = pointOf(c.gbuffer, c.ground[k]);
    const double exact = c.shapes.groundOcclusion(p);
    const double tess = convexMeshOcclusion(p, {0, 1, 0}, sphere);
    minRel = std::min(minRel, (tess - exact) / exact);
    maxRel = std::max(maxRel, (tess - exact) / exact);
    maxAbs = std::max(maxAbs, std::abs(tess - exact));
    sumBias += tess - exact;
  }
  std::printf(
      "tessellation: relative occlusion error %.3g .. %.3g, max |error| %.3g, mean %.3g over %d "
      "pixels\n",
      minRel, maxRel, maxAbs, sumBias / n, n);
  EXPECT_LE(maxRel, 0.0);
  EXPECT_GT(minRel, -1e-3);
  EXPECT_LT(maxAbs, 2e-4);
}

TEST(Truth, ErrorFallsWithRays) {
  const int counts[] = {16, 64, 256, 1024};
  GroundErrors e[4];
  for (int k = 0; k < 4; ++k) {
    e[k] = groundErrors(truth(counts[k]), counts[k]);
    std::printf(
        "%5d rays: RMS error %.3g, MAE %.3g, mean binomial sigma %.3g, mean reported std err (o >= "
        "0.1) %.3g\n",
        counts[k], e[k].rms, e[k].mae, e[k].meanSigma, e[k].meanReportedStdErr);
  }
  // 1/sqrt(N) would give 2 per step; the RMS error includes the tessellation bias, 10x below
  // the error at 1024 rays.  The reported standard error sqrt(p (1 - p) / N) halves only
  // where N p is not tiny: with fewer than about one expected hit most pixels report 0.
  // Hence the mean over pixels with occlusion >= 0.1 (N p >= 1.6 at 16 rays; 896 pixels).
  for (int k = 1; k < 4; ++k) {
    EXPECT_GT(e[k - 1].rms / e[k].rms, 1.8) << counts[k];
    EXPECT_NEAR(e[k - 1].meanReportedStdErr / e[k].meanReportedStdErr, 2.0, 0.2) << counts[k];
  }
}

TEST(Truth, SameBytesAtAnyThreadCount) {
  const AoImage one = truth(64, TruthOptions::Occluders::Baked, 7, 1);
  const AoImage three = truth(64, TruthOptions::Occluders::Baked, 7, 3);
  ASSERT_EQ(one.ao.size(), three.ao.size());
  EXPECT_EQ(std::memcmp(one.ao.data(), three.ao.data(), one.ao.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(one.stdErr.data(), three.stdErr.data(), one.stdErr.size() * sizeof(float)),
            0);
  EXPECT_EQ(one.valid, three.valid);

  const AoImage other = truth(64, TruthOptions::Occluders::Baked, 8, 3);
  size_t occluded = 0, differ = 0;
  for (size_t i : spherePlane().ground) {
    occluded += one.ao[i] < 1.0f;
    differ += one.ao[i] != other.ao[i];
  }
  EXPECT_GT(differ, occluded / 4) << "a different seed should change the image";
}

TEST(Truth, AllOccludersAddTheGround) {
  const SpherePlaneCase& c = spherePlane();
  constexpr int kRays = 256;
  const AoImage baked = truth(kRays, TruthOptions::Occluders::Baked);
  const AoImage all = truth(kRays, TruthOptions::Occluders::All);
  // Rays leave the ground upward, so the ground cannot occlude itself: bit-identical.
  for (size_t i : c.ground) {
    ASSERT_EQ(baked.ao[i], all.ao[i]) << i;
    ASSERT_EQ(baked.stdErr[i], all.stdErr[i]) << i;
  }
  // The sphere is convex, so with Baked it sees nothing; with All it sees the ground quad
  // below its tangent plane (and never itself).
  const glm::dvec3 quad[4] = {{-20, 0, -20}, {20, 0, -20}, {20, 0, 20}, {-20, 0, 20}};
  size_t within = 0, lowerHalf = 0;
  double maxErr = 0;
  for (size_t i : c.sphere) {
    ASSERT_EQ(baked.ao[i], 1.0f) << i;
    ASSERT_EQ(baked.valid[i], 1.0f) << i;
    const glm::dvec3 n = glm::normalize(glm::dvec3(c.gbuffer.normal[i]));
    const double exact = polygonOcclusion(pointOf(c.gbuffer, i), n, quad);
    const double err = (1.0 - all.ao[i]) - exact;
    within += std::abs(err) <= 3 * std::sqrt(exact * (1 - exact) / kRays);
    maxErr = std::max(maxErr, std::abs(err));
    // (1 + n.y) / 2 for an infinite ground: at most 0.3 here.
    if (n.y < -0.4) {
      ++lowerHalf;
      EXPECT_LT(all.ao[i], 0.5f) << "a point on the underside sees the ground";
    }
  }
  std::printf(
      "sphere with All: %zu pixels (%zu on the underside), %.4f within 3 sigma, max error %.3g\n",
      c.sphere.size(), lowerHalf, static_cast<double>(within) / c.sphere.size(), maxErr);
  EXPECT_GT(lowerHalf, 10u);
  EXPECT_GE(static_cast<double>(within), 0.99 * c.sphere.size());
}

TEST(Truth, BackgroundAndBadNormalsAreInvalid) {
  const SpherePlaneCase& c = spherePlane();
  GBuffer g;
  g.camera = resolveCamera(c.scene, "eye=0,6,6;target=0,0,0;up=0,1,0;fov=50", 4, 1);
  g.depth = {std::numeric_limits<float>::infinity(), 8.0f, 8.0f, 8.0f};
  g.normal = {glm::vec3(0), glm::vec3(0), glm::vec3(std::nanf(""), 1, 0), glm::vec3(0, 2, 0)};
  g.objectId = {kBackground, 1, 1, 1};
  TruthOptions o;
  o.rays = 16;
  const AoImage t = computeTruth(c.scene, g, o);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(t.ao[i], 1.0f) << i;
    EXPECT_EQ(t.valid[i], 0.0f) << i;
    EXPECT_EQ(t.stdErr[i], 0.0f) << i;
  }
  EXPECT_EQ(t.valid[3], 1.0f) << "a non-unit normal is normalised, not rejected";
}

TEST(Truth, RejectsBadOptions) {
  const SpherePlaneCase& c = spherePlane();
  TruthOptions o;
  o.rays = 0;
  EXPECT_THROW(computeTruth(c.scene, c.gbuffer, o), Error);
  o.rays = 1'000'001;
  EXPECT_THROW(computeTruth(c.scene, c.gbuffer, o), Error);
  o.rays = 4;
  o.threads = -1;
  EXPECT_THROW(computeTruth(c.scene, c.gbuffer, o), Error);
  o.threads = 0;
  GBuffer g = c.gbuffer;
  g.normal.pop_back();
  EXPECT_THROW(computeTruth(c.scene, g, o), Error);
}

}  // namespace
}  // namespace aof::measure
