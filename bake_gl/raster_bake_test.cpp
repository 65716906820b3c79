// The raster path against the naive path (the first baker) and the closed form.
#include <cmath>
#include <cstring>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "bake_gl/face_clip.h"
#include "bake_gl/field_baker.h"
#include "bake_gl/naive_renderer.h"
#include "bake_gl/raster_renderer.h"
#include "bake_gl/raycast_renderer.h"
#include "base/shapes.h"

namespace aof::bake {
namespace {

std::vector<glm::dvec3> eyesAround(double rmin, double rmax, int count) {
  std::vector<glm::dvec3> eyes;
  for (int i = 0; i < count; ++i) {
    const double t = (i + 0.5) / count;
    const double d = rmin + (rmax - rmin) * t;
    const double phi = i * 2.399963, z = 1 - 2 * t;
    eyes.push_back(d * glm::dvec3(std::sqrt(1 - z * z) * std::cos(phi), z,
                                  std::sqrt(1 - z * z) * std::sin(phi)));
  }
  return eyes;
}

TEST(RasterBake, MatchesNaiveWithoutLod) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  const TriangleMesh mesh = shapes::box({-0.7, -0.3, -0.5}, {0.6, 0.4, 0.5});
  TriangleMesh both = mesh;
  both.append(shapes::uvSphere({0.9, 0.5, 0.2}, 0.35, 48, 24), glm::dmat4(1.0));
  const std::vector<glm::dvec3> eyes = eyesAround(0.2, 3.0, 70);  // some inside the box
  std::vector<ConeSums> naive(eyes.size()), raster(eyes.size());
  makeNaiveRenderer(*ctx, both, 24)->render(eyes, naive);
  makeRasterRenderer(*ctx, both, 24, 0.0)->render(eyes, raster);
  for (size_t i = 0; i < eyes.size(); ++i) {
    const Cone a = toCone(naive[i]), b = toCone(raster[i]);
    EXPECT_NEAR(a.A, b.A, 0.004) << i;
    if (a.A > 0.01 && !isInterior(naive[i])) {
      EXPECT_GT(glm::dot(a.axis, b.axis), std::cos(1.0 * std::numbers::pi / 180)) << i;
    }
    EXPECT_EQ(isInterior(naive[i]), isInterior(raster[i])) << i;
  }
}

// A double-sided sheet modelled as two coincident quads of opposite winding (as many kit
// models build their walls) is a front face from either side for every method: none sees back
// faces there, so none calls a voxel interior because of it (kCoincidentFaces, cone.h).
TEST(RasterBake, CoincidentOppositeFacesCountAsFrontFacesForEveryMethod) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  TriangleMesh sheet = shapes::quadY(0.0, 1.0);
  TriangleMesh flipped = sheet;
  for (size_t k = 0; k < flipped.indices.size(); k += 3)
    std::swap(flipped.indices[k + 1], flipped.indices[k + 2]);
  // Each winding first in one of the two meshes, so that neither draw order decides.
  TriangleMesh frontFirst = sheet, backFirst = flipped;
  frontFirst.append(flipped, glm::dmat4(1.0));
  backFirst.append(sheet, glm::dmat4(1.0));
  std::vector<glm::dvec3> eyes;
  for (double y : {-0.5, -0.05, -1e-3, -1e-5, 1e-5, 1e-3, 0.05, 0.5})
    for (double x : {-0.6, 0.0, 0.35}) eyes.push_back({x, y, 0.2 * x + 0.1});
  for (const TriangleMesh* mesh : {&frontFirst, &backFirst}) {
    std::unique_ptr<ConeRenderer> renderers[] = {
        makeNaiveRenderer(*ctx, *mesh, 24), makeRasterRenderer(*ctx, *mesh, 24, 0.0),
        makeRasterRenderer(*ctx, *mesh, 24, 0.0, nullptr,
                           {.backFaces = false, .sampleless = false}),
        makeRaycastRenderer(*mesh, 24)};
    for (auto& r : renderers) {
      std::vector<ConeSums> sums(eyes.size());
      r->render(eyes, sums);
      for (size_t i = 0; i < eyes.size(); ++i) {
        EXPECT_GT(sums[i].covered, 1.0) << i;  // the sheet fills much of one hemisphere
        EXPECT_EQ(sums[i].backFacing, 0.0)
            << "renderer " << (&r - renderers) << " eye " << i << " sees back faces";
      }
    }
  }
}

// Back faces of closed components are culled only for eyes outside all of them; the cone
// sums (bit for bit, outside) and the interior test stay what the full draw gives.  The scene mixes
// a closed box, a closed sphere placed through a mirror (its winding reversed by append), a ground
// quad (open: never culled) and an inside-out box (closed but inward-facing: never culled).
TEST(RasterBake, BackFaceCullingKeepsTheSumsAndTheInterior) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  TriangleMesh mesh = shapes::box({-0.7, -0.3, -0.5}, {0.6, 0.4, 0.5});
  mesh.append(shapes::uvSphere({-0.9, 0.5, 0.2}, 0.35, 48, 24),
              glm::scale(glm::dmat4(1.0), glm::dvec3(-1.0, 1.0, 1.0)));
  mesh.append(shapes::quadY(-0.3, 2.0), glm::dmat4(1.0));
  TriangleMesh inward = shapes::box({-0.2, 0.9, -0.2}, {0.2, 1.3, 0.2});
  for (size_t k = 0; k < inward.indices.size(); k += 3)
    std::swap(inward.indices[k + 1], inward.indices[k + 2]);
  mesh.append(inward, glm::dmat4(1.0));
  std::vector<glm::dvec3> eyes = eyesAround(0.2, 3.0, 70);  // some inside the box
  eyes.push_back({0.0, 1.1, 0.0});                          // inside the inward box
  eyes.push_back({0.9, 0.5, 0.2});                          // inside the mirrored sphere
  std::vector<ConeSums> full(eyes.size()), culled(eyes.size());
  RasterStats fullStats, culledStats;
  makeRasterRenderer(*ctx, mesh, 24, 0.0, &fullStats, {.backFaces = false})->render(eyes, full);
  makeRasterRenderer(*ctx, mesh, 24, 0.0, &culledStats, {.backFaces = true})->render(eyes, culled);
  // Without the clusters' cones, the same sums: the cones skip only triangles the per-triangle
  // test culls.
  std::vector<ConeSums> noCones(eyes.size());
  RasterStats noConeStats;
  makeRasterRenderer(*ctx, mesh, 24, 0.0, &noConeStats, {.backFaces = true, .cones = false})
      ->render(eyes, noCones);
  EXPECT_EQ(0, std::memcmp(culled.data(), noCones.data(), culled.size() * sizeof(ConeSums)));
  EXPECT_GT(culledStats.clustersBackFacing, 0u);
  EXPECT_EQ(noConeStats.clustersBackFacing, 0u);
  EXPECT_EQ(culledStats.trianglesSubmitted, noConeStats.trianglesSubmitted);
  size_t interior = 0;
  for (size_t i = 0; i < eyes.size(); ++i) {
    EXPECT_EQ(isInterior(full[i]), isInterior(culled[i])) << i;
    interior += isInterior(full[i]) ? 1 : 0;
    if (isInterior(full[i])) continue;  // its sums are replaced by the fix-up
    // Outside, the culled back faces were hidden by the front faces in front of them: every
    // texel, so every sum, is the same.
    EXPECT_EQ(0, std::memcmp(&full[i], &culled[i], sizeof(ConeSums))) << i;
  }
  EXPECT_GE(interior, 3u);
  EXPECT_EQ(fullStats.voxelsCullingBackFaces, 0u);
  EXPECT_LE(culledStats.voxelsCullingBackFaces + interior, eyes.size());
  EXPECT_GT(culledStats.voxelsCullingBackFaces, eyes.size() / 2);
  EXPECT_LT(culledStats.trianglesSubmitted * 10, fullStats.trianglesSubmitted * 7);
}

// Dropping the triangles whose projection holds no texel centre leaves every texel, so every
// sum, bit for bit what the full draw gives.
TEST(RasterBake, TrianglesWithoutSamplesDroppedBitExactly) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  TriangleMesh mesh = shapes::uvSphere({0, 0, 0}, 1.0, 256, 128);
  mesh.append(shapes::box({1.2, -0.5, -0.5}, {1.6, 0.5, 0.5}), glm::dmat4(1.0));
  const std::vector<glm::dvec3> eyes = eyesAround(1.05, 6.0, 64);
  std::vector<ConeSums> full(eyes.size()), dropped(eyes.size());
  RasterStats fullStats, droppedStats;
  makeRasterRenderer(*ctx, mesh, 16, 0.0, &fullStats, {.backFaces = false, .sampleless = false})
      ->render(eyes, full);
  makeRasterRenderer(*ctx, mesh, 16, 0.0, &droppedStats,
                     {.backFaces = false, .sampleless = true, .edges = false})
      ->render(eyes, dropped);
  // Also those whose few texel centres all lie outside one of their edges.
  std::vector<ConeSums> edges(eyes.size());
  RasterStats edgeStats;
  makeRasterRenderer(*ctx, mesh, 16, 0.0, &edgeStats, {.backFaces = false, .sampleless = true})
      ->render(eyes, edges);
  EXPECT_EQ(0, std::memcmp(full.data(), edges.data(), full.size() * sizeof(ConeSums)));
  EXPECT_GT(edgeStats.trianglesWithoutSamples, droppedStats.trianglesWithoutSamples);
  EXPECT_EQ(edgeStats.trianglesSubmitted + edgeStats.trianglesWithoutSamples,
            fullStats.trianglesSubmitted);
  EXPECT_EQ(0, std::memcmp(full.data(), dropped.data(), full.size() * sizeof(ConeSums)));
  EXPECT_EQ(fullStats.trianglesWithoutSamples, 0u);
  EXPECT_GT(droppedStats.trianglesWithoutSamples * 2, fullStats.trianglesSubmitted);
  EXPECT_EQ(droppedStats.trianglesSubmitted + droppedStats.trianglesWithoutSamples,
            fullStats.trianglesSubmitted);
}

// A cluster inside one face's frustum goes through that face alone: the same triangles reach GL
// as through the six faces' outcodes, so the same sums bit for bit, near the surface (where
// clusters straddle faces) and far from it (where most lie in one), with and without back-face
// culling.
TEST(RasterBake, SoleFaceClustersGiveTheSixFacesResult) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  TriangleMesh mesh = shapes::uvSphere({0, 0, 0}, 1.0, 128, 64);
  mesh.append(shapes::quadY(-1.0, 3.0), glm::dmat4(1.0));  // open: never back-face culled
  std::vector<glm::dvec3> eyes = eyesAround(1.01, 8.0, 80);
  eyes.push_back({1.0, 0.0, 0.0});  // on the surface: in every cluster's sphere around it
  for (bool backFaces : {false, true}) {
    std::vector<ConeSums> six(eyes.size()), sole(eyes.size());
    RasterStats sixStats, soleStats;
    makeRasterRenderer(*ctx, mesh, 16, 0.0, &sixStats, {.backFaces = backFaces, .soleFace = false})
        ->render(eyes, six);
    makeRasterRenderer(*ctx, mesh, 16, 0.0, &soleStats, {.backFaces = backFaces})
        ->render(eyes, sole);
    EXPECT_EQ(0, std::memcmp(six.data(), sole.data(), six.size() * sizeof(ConeSums)));
    EXPECT_EQ(sixStats.trianglesSubmitted, soleStats.trianglesSubmitted);
    EXPECT_EQ(sixStats.trianglesWithoutSamples, soleStats.trianglesWithoutSamples);
    EXPECT_EQ(sixStats.clustersInOneFace, 0u);
    EXPECT_GT(soleStats.clustersInOneFace, 0u);
  }
}

// Without the back-face and sample tests, a triangle reaches a face's list exactly when its
// corners are not all outside one side of the face's frustum (or all behind its eye): the
// clusters' sphere tests never drop more than that. Counted here from the scalar outcodes of
// the positions as the renderer rounds them (relative to the mesh's centre, then to the eye),
// with the sole-face path on and off.
TEST(RasterBake, FrustumCullKeepsExactlyThePairsNotOutsideOneSide) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  TriangleMesh mesh = shapes::uvSphere({0.1, -0.2, 0.3}, 1.0, 48, 24);
  mesh.append(shapes::box({1.2, -0.5, -0.5}, {1.6, 0.5, 0.5}), glm::dmat4(1.0));
  std::vector<glm::dvec3> eyes = eyesAround(0.3, 5.0, 40);  // inside the sphere too
  eyes.push_back({1.4, 0.0, 0.0});                          // inside the box
  const glm::dvec3 origin = mesh.bounds().center();
  size_t expected = 0;
  for (const glm::dvec3& eye : eyes) {
    const glm::vec3 eyeF(eye - origin);
    for (size_t k = 0; k < mesh.indices.size(); k += 3) {
      uint32_t allOutside = ~0u;
      for (int j = 0; j < 3; ++j) {
        glm::vec2 tile[6];
        const glm::vec3 local(glm::dvec3(mesh.positions[mesh.indices[k + j]]) - origin);
        allOutside &= clipOutcodes(local - eyeF, 8.0f, tile);
      }
      for (int f = 0; f < 6; ++f) expected += (allOutside >> (kOutcodeBits * f) & 31u) ? 0 : 1;
    }
  }
  for (bool soleFace : {true, false}) {
    std::vector<ConeSums> sums(eyes.size());
    RasterStats stats;
    makeRasterRenderer(*ctx, mesh, 16, 0.0, &stats,
                       {.backFaces = false, .sampleless = false, .soleFace = soleFace})
        ->render(eyes, sums);
    EXPECT_EQ(stats.trianglesSubmitted, expected) << "soleFace " << soleFace;
    EXPECT_EQ(stats.clustersInOneFace > 0, soleFace);
  }
}

// The sample test's margin covers GL's snapping: llvmpipe's 8 sub-pixel bits keep the 1/64 px
// margin; at the 4 bits GL allows, a corner may move by 1/32 px, and the margin grows past it.
TEST(RasterBake, SampleMarginCoversTheSubpixelSnapping) {
  EXPECT_FLOAT_EQ(sampleMarginPixels(8), 1.0f / 64.0f);
  EXPECT_FLOAT_EQ(sampleMarginPixels(12), 1.0f / 64.0f);
  EXPECT_GE(sampleMarginPixels(4), 2.0f / 32.0f);
  EXPECT_GE(sampleMarginPixels(6), 2.0f / 128.0f);
  EXPECT_EQ(sampleMarginPixels(0), sampleMarginPixels(4));  // a GL that says less than allowed
  for (int bits = 4; bits <= 16; ++bits)
    EXPECT_GE(sampleMarginPixels(bits), 2.0f * std::ldexp(1.0f, -(bits + 1))) << bits;
}

TEST(RaycastBake, MatchesNaive) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  TriangleMesh both = shapes::box({-0.7, -0.3, -0.5}, {0.6, 0.4, 0.5});
  both.append(shapes::uvSphere({0.9, 0.5, 0.2}, 0.35, 48, 24), glm::dmat4(1.0));
  const std::vector<glm::dvec3> eyes = eyesAround(0.2, 3.0, 50);
  std::vector<ConeSums> naive(eyes.size()), rays(eyes.size());
  makeNaiveRenderer(*ctx, both, 24)->render(eyes, naive);
  makeRaycastRenderer(both, 24)->render(eyes, rays);
  for (size_t i = 0; i < eyes.size(); ++i) {
    EXPECT_NEAR(toCone(naive[i]).A, toCone(rays[i]).A, 0.004) << i;
    EXPECT_EQ(isInterior(naive[i]), isInterior(rays[i])) << i;
  }
}

TEST(RasterBake, SphereClosedFormWithLod) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  const TriangleMesh sphere = shapes::uvSphere({0, 0, 0}, 1.0, 256, 128);
  RasterStats stats;
  auto renderer = makeRasterRenderer(*ctx, sphere, 32, 0.5, &stats);
  const std::vector<glm::dvec3> eyes = eyesAround(1.3, 7.0, 40);
  std::vector<ConeSums> sums(eyes.size());
  renderer->render(eyes, sums);
  for (size_t i = 0; i < eyes.size(); ++i) {
    const double d = glm::length(eyes[i]);
    const Cone c = toCone(sums[i]);
    EXPECT_NEAR(c.A, 1 - std::sqrt(1 - 1 / (d * d)), 0.01) << d;
    EXPECT_GT(glm::dot(glm::dvec3(c.axis), -eyes[i] / d), std::cos(2.0 * std::numbers::pi / 180))
        << d;
  }
  // Culling and simplification keep most triangles away from the rasteriser.
  EXPECT_LT(stats.trianglesSubmitted * 4, stats.trianglesNaive);
}

TEST(RasterBake, SameResultWhateverTheBatch) {
  auto ctx = gl::createContext(gl::Backend::Egl);
  const TriangleMesh sphere = shapes::uvSphere({0, 0, 0}, 1.0, 64, 32);
  auto renderer = makeRasterRenderer(*ctx, sphere, 16, 0.5);
  const std::vector<glm::dvec3> eyes = eyesAround(1.2, 4.0, 40);
  std::vector<ConeSums> all(eyes.size()), one(1);
  renderer->render(eyes, all);
  renderer->render(std::span(eyes).subspan(37, 1), one);
  // Slot 5 of the second batch vs slot 0 of a batch of one: the atlas tile differs.
  const Cone a = toCone(all[37]), b = toCone(one[0]);
  EXPECT_NEAR(a.A, b.A, 1e-3);
  // The render culls a batch while the one before it is drawn: the sums are those of the
  // batches (32 voxels each) rendered one call at a time, bit for bit.
  std::vector<ConeSums> first(32), rest(eyes.size() - 32);
  renderer->render(std::span(eyes).first(32), first);
  renderer->render(std::span(eyes).subspan(32), rest);
  for (size_t i = 0; i < eyes.size(); ++i) {
    const ConeSums& batched = i < 32 ? first[i] : rest[i - 32];
    EXPECT_EQ(all[i].weightedDirection, batched.weightedDirection) << i;
    EXPECT_EQ(all[i].covered, batched.covered) << i;
    EXPECT_EQ(all[i].backFacing, batched.backFacing) << i;
  }
}

}  // namespace
}  // namespace aof::bake

namespace aof::bake {
namespace {

FieldBakeRequest sphereRequest(const TriangleMesh& sphere, double refine) {
  FieldBakeRequest r;
  r.object = &sphere;
  r.res = glm::ivec3(12);
  r.box = Box{glm::dvec3(-3.0), glm::dvec3(3.0)};
  r.cube = 16;
  r.method = Method::Raster;
  r.refineTolerance = refine;
  return r;
}

TEST(RefineBake, InterpolatesWhereNeighboursAgreeAndStaysClose) {
  const TriangleMesh sphere = shapes::uvSphere({0, 0, 0}, 1.0, 48, 24);
  GlWorkerPool pool(gl::Backend::Egl, 1);
  const FieldBakeResult full = bakeField(pool, sphereRequest(sphere, 0.0));
  const FieldBakeResult refined = bakeField(pool, sphereRequest(sphere, 0.02));
  EXPECT_EQ(full.renderedVoxels + full.provenInteriorVoxels, full.field.voxelCount());
  EXPECT_LT(refined.renderedVoxels, full.field.voxelCount() * 3 / 4);
  double worst = 0.0;
  for (size_t i = 0; i < full.field.voxelCount(); ++i)
    worst = std::max(
        worst, static_cast<double>(std::abs(full.field.voxels[i].w - refined.field.voxels[i].w)));
  EXPECT_LT(worst, 0.03);
}

// A sheet smaller than the lattice, just under a voxel between lattice points: its corners
// see it from a voxel away, small and alike, and agree; the voxel itself sees it cover most
// of its lower hemisphere.  Within a stride of the surface the voxel is rendered, not
// interpolated (A about 0.01 from the corners, against about 0.7).
TEST(RefineBake, RendersVoxelsNearTheSurfaceHoweverTheCornersAgree) {
  const TriangleMesh sheet = shapes::quadY(-0.05, 0.15);
  FieldBakeRequest r;
  r.object = &sheet;
  r.res = glm::ivec3(11);
  r.box = Box{glm::dvec3(-5.5), glm::dvec3(5.5)};  // voxel (5, 5, 5) centred on the origin
  r.cube = 32;
  r.boundary = Boundary::None;
  GlWorkerPool pool(gl::Backend::Egl, 1);
  const FieldBakeResult full = bakeField(pool, r);
  r.refineTolerance = 0.05;
  const FieldBakeResult refined = bakeField(pool, r);
  const size_t centre = full.field.index(5, 5, 5);
  EXPECT_GT(full.field.voxels[centre].w, 0.5f);
  EXPECT_NEAR(refined.field.voxels[centre].w, full.field.voxels[centre].w, 1e-6);
  EXPECT_LT(refined.renderedVoxels, full.renderedVoxels / 2);  // far from the sheet it does refine
}

TEST(RefineBake, SameFieldAtAnyThreadCount) {
  const TriangleMesh sphere = shapes::uvSphere({0, 0, 0}, 1.0, 48, 24);
  GlWorkerPool one(gl::Backend::Egl, 1), two(gl::Backend::Egl, 2);
  const FieldBakeResult a = bakeField(one, sphereRequest(sphere, 0.02));
  const FieldBakeResult b = bakeField(two, sphereRequest(sphere, 0.02));
  ASSERT_EQ(a.field.voxels.size(), b.field.voxels.size());
  EXPECT_EQ(0, std::memcmp(a.field.voxels.data(), b.field.voxels.data(),
                           a.field.voxels.size() * sizeof(glm::vec4)));
  EXPECT_EQ(a.renderedVoxels, b.renderedVoxels);
}

}  // namespace
}  // namespace aof::bake
