// Numerical stability of the apply math, the field formats and the readers on the stiff and
// extreme cases of issue 7 (docs/stability.md).  Each test asserts a property that can fail:
// finite and within [0, 1], agreement with a closed form, small changes for small
// perturbations, or a clear aof::Error.  The bake-level cases are in
// tests/cli/test_stability_cli.py.
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>

#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <sys/stat.h>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "apply/engine.h"
#include "apply/field_eval.h"
#include "bake_gl/field_fixup.h"
#include "base/error.h"
#include "base/exr_slice.h"
#include "base/field.h"
#include "base/gbuffer.h"
#include "base/occlusion.h"
#include "base/scene.h"

namespace aof {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::filesystem::path kFuzz = AOFIELD_SOURCE_DIR "/tests/fuzz";

bool unitInterval(double v) {
  return std::isfinite(v) && v >= 0.0 && v <= 1.0;
}

// ---------------------------------------------------------------- the occlusion models

TEST(StabilityOcclusion, FiniteAndBoundedOnEveryHostileInput) {
  const double values[] = {kNaN,       kInf, -kInf,     -1e300, -2,     -1 - 1e-12, -1,
                           -1 + 1e-12, -0.5, -1e-300,   0,      1e-300, 1e-12,      0.5,
                           1 - 1e-12,  1,    1 + 1e-12, 2,      1e300};
  for (double A : values)
    for (double c : values)
      for (OcclusionModel m : {OcclusionModel::Cap, OcclusionModel::Cone})
        EXPECT_TRUE(unitInterval(occlusion(m, A, c))) << "A " << A << " cosB " << c;
}

TEST(StabilityOcclusion, CapMatchesClosedFormsAtTheStiffEnds) {
  // A = 1 (the whole hemisphere): (1 + cos b) / 2; the axis perpendicular to the normal
  // (cos b = 0) and opposite (cos b = -1) included.
  for (double c = -1.0; c <= 1.0; c += 1.0 / 64)
    EXPECT_NEAR(capOcclusion(1.0, c), (1 + c) / 2, 1e-12) << c;
  EXPECT_NEAR(capOcclusion(1.0, 0.0), 0.5, 1e-12);
  EXPECT_EQ(capOcclusion(1.0, -1.0), 0.0);
  // Any cap below the horizon casts nothing; a cap on the normal casts sin^2 s.
  for (double A : {1e-9, 1e-4, 0.1, 0.5, 0.9}) {
    EXPECT_EQ(capOcclusion(A, -1.0), 0.0);
    EXPECT_NEAR(capOcclusion(A, 1.0), A * (2 - A), 1e-12);
  }
  // Vanishing caps: o / A stays bounded (o <= sin^2 s = A (2 - A)).
  for (double c : {-0.5, 0.0, 0.3, 1.0}) EXPECT_LE(capOcclusion(1e-12, c), 2.1e-12);
}

// Lipschitz-style continuity on a fine grid: across the region seams (cap wholly above,
// straddling, wholly below the horizon) no step is larger than the grid can explain.
TEST(StabilityOcclusion, ContinuousAcrossTheHorizonSeams) {
  const int n = 400;
  double worstA = 0, worstC = 0;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double A = static_cast<double>(i) / n, c = -1.0 + 2.0 * j / n;
      const double o = capOcclusion(A, c);
      if (i < n) worstA = std::max(worstA, std::abs(capOcclusion(A + 1.0 / n, c) - o));
      if (j < n) worstC = std::max(worstC, std::abs(capOcclusion(A, c + 2.0 / n) - o));
    }
  std::printf("cap model: largest step %.5f per dA = %.4f, %.5f per dcosB = %.4f\n", worstA,
              1.0 / n, worstC, 2.0 / n);
  EXPECT_LT(worstA, 4.0 / n);         // |do/dA| <= 2 (sin^2 s = A (2 - A))
  EXPECT_LT(worstC, 1.05 * 2.0 / n);  // |do/dcos b| <= sin^2 s <= 1
}

// ---------------------------------------------------------------- fields at one receiver

// A field with `res` voxels over [-1, 1]^3, every voxel `texel` (RGBA8).
apply::FieldInstance uniformField(glm::ivec3 res, std::array<uint8_t, 4> texel) {
  FieldVolume v;
  v.res = res;
  v.box = Box{glm::dvec3(-1), glm::dvec3(1)};
  v.voxels.assign(v.voxelCount(), glm::vec4(0));
  apply::FieldInstance f;
  f.node = "F";
  f.nodeIndex = 0;
  f.box = v.box;
  f.res = res;
  f.rgba8 = toRuntime(v);
  for (int z = 0; z < res.z; ++z)
    for (int y = 0; y < res.y; ++y)
      for (int x = 0; x < res.x; ++x)
        for (int c = 0; c < 4; ++c) f.rgba8.texel(x, y, z)[c] = texel[c];
  f.isSelf = {1};
  return f;
}

TEST(StabilityApply, HostileReceiversStayFiniteAndBounded) {
  // Axis +y, A = 1 (255): the stiffest cone.
  const apply::FieldInstance f = uniformField({3, 3, 3}, {128, 255, 128, 255});
  const glm::dvec3 points[] = {{0, 0, 0},    {1, 0, 0},    {-1, -1, -1},
                               {1, 1, 1},    {1, 0.3, -1}, {std::nextafter(1.0, 2.0), 0, 0},
                               {kNaN, 0, 0}, {kInf, 0, 0}, {1e300, 0, 0}};
  const glm::dvec3 normals[] = {{0, 1, 0},         {0, -1, 0},   {1, 0, 0},        {0, 0, 0},
                                {kNaN, 0, 0},      {kInf, 0, 0}, {-kInf, kInf, 0}, {1e-300, 0, 0},
                                {1e300, 1e300, 0}, {0, 1, 1e-17}};
  for (double offset : {0.0, 0.5})
    for (OcclusionModel m : {OcclusionModel::Cap, OcclusionModel::Cone})
      for (const glm::dvec3& p : points)
        for (const glm::dvec3& n : normals)
          for (bool self : {false, true}) {
            apply::ApplySettings s;
            s.model = m;
            s.normalOffset = offset;
            const double o = apply::fieldOcclusion(f, p, n, self, s);
            EXPECT_TRUE(unitInterval(o)) << "p " << p.x << "," << p.y << "," << p.z << " n " << n.x
                                         << "," << n.y << "," << n.z << " offset " << offset;
          }
}

TEST(StabilityApply, PointsExactlyOnTheBoxFacesEdgesAndCorners) {
  // The box is closed: a point on a face, edge or corner samples the clamped edge voxels and
  // gets the same value as a point a hair inside; a hair outside gets 0.
  const apply::FieldInstance f = uniformField({4, 4, 4}, {128, 255, 128, 200});
  apply::ApplySettings s;
  s.normalOffset = 0;
  const glm::dvec3 n(0, 1, 0);
  const double inside = apply::fieldOcclusion(f, {0, 0, 0}, n, false, s);
  EXPECT_GT(inside, 0.5);
  for (const glm::dvec3& p : {glm::dvec3(1, 0, 0), glm::dvec3(-1, 0.2, 0), glm::dvec3(1, 1, 0),
                              glm::dvec3(1, -1, 1), glm::dvec3(-1, -1, -1)}) {
    EXPECT_NEAR(apply::fieldOcclusion(f, p, n, false, s), inside, 1e-12);
    EXPECT_NEAR(apply::fieldOcclusion(f, p * (1 - 1e-12), n, false, s), inside, 1e-12);
    EXPECT_EQ(apply::fieldOcclusion(f, p * (1 + 1e-12), n, false, s), 0.0);
  }
}

TEST(StabilityApply, NormalsPerpendicularAndOppositeToTheAxis) {
  const apply::FieldInstance f = uniformField({2, 2, 2}, {128, 255, 128, 255});  // axis ~ +y
  apply::ApplySettings s;
  s.normalOffset = 0;
  const double axisY = 255 / 255.0 * 2 - 1, axisX = 128 / 255.0 * 2 - 1;
  const double tilt = std::atan2(axisX, axisY);  // the RGBA8 axis is 0.22 degrees off +y
  // Perpendicular: half the hemisphere (A = 1 gives (1 + cos b) / 2).
  const double perp =
      apply::fieldOcclusion(f, {0, 0, 0}, {std::cos(tilt), -std::sin(tilt), 0}, false, s);
  EXPECT_NEAR(perp, 0.5, 1e-9);
  EXPECT_NEAR(apply::fieldOcclusion(f, {0, 0, 0}, {0, -1, 0}, false, s), 0.0, 1e-5);  // opposite
  EXPECT_NEAR(apply::fieldOcclusion(f, {0, 0, 0}, {0, 1, 0}, false, s), 1.0, 1e-5);   // along
  // Small turns of the normal about perpendicular give small changes.
  for (double e : {1e-9, 1e-6, 1e-3}) {
    const double o = apply::fieldOcclusion(
        f, {0, 0, 0}, glm::normalize(glm::dvec3(std::cos(tilt), -std::sin(tilt) + e, 0)), false, s);
    EXPECT_NEAR(o, perp, e);
  }
}

TEST(StabilityApply, Rgba8AxesThatCancelNeverGiveNaN) {
  // Two voxels with opposite RGBA8 axes: (0,0,0) decodes to (-1,-1,-1), (255,255,255) to
  // (1,1,1); halfway between them trilinear filtering gives an axis of length exactly 0.
  apply::FieldInstance f = uniformField({2, 1, 1}, {0, 0, 0, 255});
  for (int c = 0; c < 3; ++c) f.rgba8.texel(1, 0, 0)[c] = 255;
  const apply::ConeSample mid = apply::sampleField(f, {0.5, 0, 0});
  EXPECT_EQ(glm::length(mid.axis), 0.0);
  apply::ApplySettings s;
  s.normalOffset = 0;
  for (OcclusionModel m : {OcclusionModel::Cap, OcclusionModel::Cone}) {
    s.model = m;
    for (int i = 0; i <= 100; ++i) {  // across the cancellation point (x = 0 in the box [-1, 1])
      const double x = -0.02 + 0.0004 * i;
      ASSERT_TRUE(unitInterval(apply::fieldOcclusion(f, {x, 0, 0}, {0, 1, 0}, false, s))) << x;
    }
    // The axis flips there (a voxel between two occluders): the value at the crossing is the
    // horizon value, between the two one-sided limits, not NaN.
    const double left = apply::fieldOcclusion(f, {-1e-9, 0, 0}, {0, 1, 0}, false, s);
    const double at = apply::fieldOcclusion(f, {0, 0, 0}, {0, 1, 0}, false, s);
    const double right = apply::fieldOcclusion(f, {1e-9, 0, 0}, {0, 1, 0}, false, s);
    std::printf("%s: axes cancelling at A = 1: %.4f | %.4f | %.4f\n",
                m == OcclusionModel::Cap ? "cap" : "cone", left, at, right);
    EXPECT_GE(at, std::min(left, right) - 1e-9);
    EXPECT_LE(at, std::max(left, right) + 1e-9);
  }
  // Every byte value on the diagonal, including 127 and 128 (the two nearest zero).
  for (int b = 0; b < 256; ++b) {
    const apply::FieldInstance g =
        uniformField({1, 1, 1}, {uint8_t(b), uint8_t(b), uint8_t(b), uint8_t(255 - b)});
    for (const glm::dvec3& n : {glm::dvec3(0, 1, 0), glm::normalize(glm::dvec3(-1, -1, -1))})
      EXPECT_TRUE(
          unitInterval(apply::fieldOcclusion(g, {0.1, 0.2, 0.3}, n, true, apply::ApplySettings{})))
          << b;
  }
}

TEST(StabilityApply, GrazingFieldsAreContinuous) {
  // A field rotated so its axis sweeps through the receiver's tangent plane.
  apply::FieldInstance f = uniformField({4, 4, 4}, {128, 255, 128, 128});
  apply::ApplySettings s;
  s.normalOffset = 0;
  double previous = -1, worst = 0;
  for (int i = 0; i <= 2000; ++i) {
    const double angle =
        std::numbers::pi / 2 - 0.05 + 0.1 * i / 2000;  // +-2.9 degrees about grazing
    f.worldFromObject = glm::rotate(glm::dmat4(1.0), angle, glm::dvec3(0, 0, 1));
    f.objectFromWorld = glm::inverse(f.worldFromObject);
    const double o = apply::fieldOcclusion(f, {0, 0, 0}, {0, 1, 0}, false, s);
    ASSERT_TRUE(unitInterval(o));
    if (previous >= 0) worst = std::max(worst, std::abs(o - previous));
    previous = o;
  }
  std::printf("grazing field (A = 0.5): largest step %.2e per 5e-5 rad\n", worst);
  EXPECT_LT(worst, 1e-4);
}

TEST(StabilityApply, SixtyFourOverlappingFieldsOnOnePixel) {
  apply::FieldSet set;
  for (int k = 0; k < 64; ++k) {
    apply::FieldInstance f =
        uniformField({2, 2, 2}, {128, 255, 128, static_cast<uint8_t>(64 + 2 * k)});
    f.worldFromObject = glm::rotate(glm::dmat4(1.0), 0.01 * k, glm::dvec3(1, 0, 0));
    f.objectFromWorld = glm::inverse(f.worldFromObject);
    set.fields.push_back(std::move(f));
  }
  Camera cam;
  cam.width = 3;
  cam.height = 3;
  cam.yfov = 0.5;
  cam.cameraToWorld =
      glm::inverse(glm::lookAt(glm::dvec3(0, 3, 0.001), glm::dvec3(0), glm::dvec3(0, 0, -1)));
  GBuffer g;
  g.camera = cam;
  g.depth.assign(9, 3.0f);
  g.normal.assign(9, glm::vec3(0, 1, 0));
  g.objectId.assign(9, 5);
  apply::ApplySettings s;
  s.normalOffset = 0;
  auto engine = apply::makeReferenceEngine();
  engine->prepare(g, set, s);
  const AoImage ao = engine->run();
  double expected = 1.0;
  for (const apply::FieldInstance& f : set.fields)
    expected *= 1.0 - apply::fieldOcclusion(f, g.worldPoint(1, 1), {0, 1, 0}, false, s);
  std::printf("64 overlapping fields: AO %.3e at the centre pixel (product of the 64 terms %.3e)\n",
              ao.ao[4], expected);
  EXPECT_TRUE(unitInterval(ao.ao[4]));
  EXPECT_NEAR(ao.ao[4], expected, 1e-6);
}

TEST(StabilityApply, GBufferWithHostilePixels) {
  // Zero-length, non-finite and denormal normals; background, NaN, zero and negative depth.
  const float inf = std::numeric_limits<float>::infinity(),
              nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<std::pair<float, glm::vec3>> pixels = {
      {2.0f, {0, 0, 0}},  {2.0f, {nan, 0, 1}}, {2.0f, {inf, 0, 0}},       {2.0f, {1e-30f, 0, 0}},
      {2.0f, {0, 0, 1}},  {inf, {0, 0, 1}},    {nan, {0, 0, 1}},          {0.0f, {0, 0, 1}},
      {-1.0f, {0, 0, 1}}, {1e30f, {0, 0, 1}},  {2.0f, {3e38f, 3e38f, 0}}, {2.0f, {0, 0, -1}}};
  GBuffer g;
  g.camera.width = static_cast<int>(pixels.size());
  g.camera.height = 1;
  g.camera.yfov = 0.8;
  g.camera.cameraToWorld = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, 2));
  for (const auto& [d, n] : pixels) {
    g.depth.push_back(d);
    g.normal.push_back(n);
    g.objectId.push_back(0);
  }
  g.objectId[4] = kBackground;
  apply::FieldSet set;
  set.fields.push_back(uniformField({4, 4, 4}, {128, 128, 255, 255}));
  for (double offset : {0.0, 0.5}) {
    apply::ApplySettings s;
    s.normalOffset = offset;
    auto engine = apply::makeReferenceEngine();
    engine->prepare(g, set, s);
    const AoImage ao = engine->run();
    for (size_t i = 0; i < pixels.size(); ++i) {
      EXPECT_TRUE(unitInterval(ao.ao[i])) << i;
      EXPECT_TRUE(ao.valid[i] == 0.0f || ao.valid[i] == 1.0f) << i;
    }
    EXPECT_EQ(ao.valid[0], 0.0f);   // zero normal: not a receiver
    EXPECT_EQ(ao.valid[1], 0.0f);   // NaN normal
    EXPECT_EQ(ao.valid[4], 0.0f);   // background id
    EXPECT_EQ(ao.valid[5], 0.0f);   // background depth
    EXPECT_EQ(ao.valid[6], 0.0f);   // NaN depth
    EXPECT_EQ(ao.valid[10], 1.0f);  // huge but finite normal: normalised
  }
}

// ---------------------------------------------------------------- resolutions and formats

TEST(StabilityField, OneVoxelThickSingleVoxelAndLargestResolution) {
  for (glm::ivec3 res : {glm::ivec3(1, 1, 1), glm::ivec3(8, 1, 8), glm::ivec3(1, 5, 1),
                         glm::ivec3(kMaxFieldRes, 2, 1), glm::ivec3(1, 1, kMaxFieldRes)}) {
    apply::FieldInstance f = uniformField(res, {128, 255, 128, 180});
    const auto bytes = encodeRuntimeField(f.rgba8);
    const RuntimeField back = decodeRuntimeField(bytes, "mem");
    EXPECT_EQ(back.texels, f.rgba8.texels);
    for (const glm::dvec3& g : {glm::dvec3(-0.5), glm::dvec3(0), glm::dvec3(res - 1),
                                glm::dvec3(res) - 0.5, glm::dvec3(1e9)}) {
      const apply::ConeSample c = apply::sampleField(f, g);
      EXPECT_NEAR(c.A, 180 / 255.0, 1e-12);
    }
    apply::ApplySettings s;
    EXPECT_TRUE(unitInterval(apply::fieldOcclusion(f, {0.99, -0.99, 0.5}, {0, 1, 0}, true, s)));
  }
  // One past the largest, and zero, are clear errors.
  RuntimeField r = uniformField({2, 2, 2}, {0, 0, 0, 0}).rgba8;
  auto bytes = encodeRuntimeField(r);
  for (uint32_t bad : {0u, static_cast<uint32_t>(kMaxFieldRes + 1), 0xFFFFFFFFu}) {
    auto b = bytes;
    std::memcpy(b.data() + 16, &bad, 4);
    EXPECT_THROW(decodeRuntimeField(b, "mem"), Error);
  }
}

TEST(StabilityField, BoundaryRemapWhenNothingOrEverythingIsOccluded) {
  for (float a : {0.0f, 1e-8f, 0.5f, 1.0f - 1e-7f, 1.0f})
    for (Boundary b : {Boundary::Max, Boundary::Fade, Boundary::None}) {
      FieldVolume f;
      f.res = {3, 3, 3};
      f.box = Box{glm::dvec3(-1), glm::dvec3(1)};
      f.boundary = b;
      f.voxels.assign(f.voxelCount(), glm::vec4(0, 1, 0, a));
      bake::applyBoundary(f);
      for (const glm::vec4& v : f.voxels) EXPECT_TRUE(unitInterval(v.w)) << a;
      if (b == Boundary::Max && a == 0.0f) {
        for (const glm::vec4& v : f.voxels) EXPECT_EQ(v.w, 0.0f);  // all A = 0: no 0/0
      }
    }
}

TEST(StabilityField, InteriorFixupWhenEveryVoxelIsInside) {
  for (glm::ivec3 res : {glm::ivec3(1), glm::ivec3(3), glm::ivec3(4, 1, 2)}) {
    FieldVolume f;
    f.res = res;
    f.box = Box{glm::dvec3(-1), glm::dvec3(1)};
    f.voxels.assign(f.voxelCount(), glm::vec4(0, 0, 0, 1));
    std::vector<uint8_t> interior(f.voxelCount(), 1);
    bake::fixInteriorVoxels(f, interior);  // nothing outside to learn from: keeps the bake
    for (const glm::vec4& v : f.voxels) EXPECT_TRUE(unitInterval(v.w) && std::isfinite(v.x));
    interior[0] = 0;  // one exterior voxel seeing nothing
    f.voxels.assign(f.voxelCount(), glm::vec4(0, 0, 0, 1));
    f.voxels[0] = glm::vec4(0, 0, 0, 0);
    bake::fixInteriorVoxels(f, interior);
    for (const glm::vec4& v : f.voxels)
      EXPECT_TRUE(unitInterval(v.w) && std::isfinite(v.x) && std::isfinite(v.y) &&
                  std::isfinite(v.z));
  }
}

// ---------------------------------------------------------------- readers (fuzz findings)

// The G-buffer seed's bytes, and the same with its data window rewritten.
std::string gbufferSeed() {
  std::ifstream in(kFuzz / "corpus/fuzz_gbuffer_exr/g.exr", std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
std::string withDataWindow(std::string bytes, const std::array<int32_t, 4>& window) {
  const size_t at = bytes.find(std::string("dataWindow\0box2i\0", 17));
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) std::memcpy(bytes.data() + at + 17 + 4, window.data(), 16);
  return bytes;
}

// Expects GBuffer::read of these bytes to fail with a message holding `expect`.
void expectGBufferRefused(const std::string& bytes, const std::string& expect) {
  const auto path = std::filesystem::temp_directory_path() /
                    (std::string("aof_stability_refused_") + std::to_string(::getpid()) + ".exr");
  std::ofstream(path, std::ios::binary) << bytes;
  try {
    GBuffer::read(path);
    ADD_FAILURE() << "accepted, expected: " << expect;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(StabilityReaders, ExrWhoseAttributeClaimsGigabytesIsRefusedQuickly) {
  // Found by tests/fuzz/fuzz_field_exr: a 700-byte field EXR whose opaque attribute claims
  // ~200 MB made OpenEXR allocate (and ASan clear) it on every read: 7 s per read under ASan.
  const auto path = kFuzz / "regressions/fuzz_field_exr/opaque-attribute-claims-gigabytes.exr";
  try {
    readFieldExr(path);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the file holds"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(GBuffer::read(path), Error);
  EXPECT_THROW(AoImage::read(path), Error);
}

TEST(StabilityReaders, ChannelListEndingBeforeItsSizeIsRefused) {
  // Found by tests/fuzz/fuzz_gbuffer_exr (a libFuzzer timeout under ASan): a 1089-byte AO image
  // whose channel list ends after one channel while its size says 104 bytes. OpenEXR parses a
  // channel list up to its empty name, not to its size, so it read the rest as attributes and
  // took garbage for one claiming gigabytes.
  const auto path = kFuzz / "regressions/fuzz_gbuffer_exr/timeout-channel-list-ends-early.exr";
  for (auto read : {+[](const std::filesystem::path& p) { AoImage::read(p); },
                    +[](const std::filesystem::path& p) { GBuffer::read(p); }}) {
    try {
      read(path);
      FAIL() << "accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("channel list that ends before its size"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(StabilityReaders, ChunkBufferLargerThanAnyOfOursIsRefused) {
  // Found by tests/fuzz/fuzz_gbuffer_exr after the channel-list fix (a timeout under ASan): a
  // 969-byte G-buffer whose data window is 3997704 x 6 pixels, under kMaxExrPixels, with ZIP's
  // 16 lines a chunk: OpenEXR allocated a 1.3 GB line buffer before reading a pixel.
  const auto path = kFuzz / "regressions/fuzz_gbuffer_exr/timeout-line-buffer-of-a-wide-window.exr";
  try {
    GBuffer::read(path);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a chunk of 3997704x16 pixels of 20 bytes"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(AoImage::read(path), Error);
}

TEST(StabilityReaders, DataWindowSpanningTheIntRangeIsAClearError) {
  // Found by tests/fuzz/fuzz_gbuffer_exr (UBSan): a window 2^32 wide and high made the pixel
  // count's product overflow int64; now each side is checked first. The regression input,
  // then the seed with the window widened to the whole int range.
  EXPECT_THROW(
      GBuffer::read(kFuzz / "regressions/fuzz_gbuffer_exr/ubsan-window-product-overflows.exr"),
      Error);
  expectGBufferRefused(
      withDataWindow(gbufferSeed(),
                     {std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::min(),
                      std::numeric_limits<int32_t>::max(), std::numeric_limits<int32_t>::max()}),
      "4294967296x4294967296");
}

TEST(StabilityReaders, ADataWindowFarFromTheOriginReadsTheSamePixels) {
  // Found by tests/fuzz/fuzz_gbuffer_exr (UBSan): the readers formed the slice's base pointer by
  // subtracting the window's origin from the plane's address, which overflowed for a window far
  // from (0, 0) (undefined behaviour; the input is in regressions/fuzz_gbuffer_exr, replayed
  // under the sanitizers). An AO image whose window starts as far out as OpenEXR writes,
  // 2^30 - 8 across and -2^30 + 8 down, must read like one at (0, 0).
  constexpr int kFar = (1 << 30) - 8;
  for (const Imath::V2i& origin : {Imath::V2i(0, 0), Imath::V2i(kFar, -kFar)}) {
    const int w = 5, h = 3;
    const Imath::Box2i window(origin, origin + Imath::V2i(w - 1, h - 1));
    Imf::Header header(window, window);
    header.channels().insert("AO", Imf::Channel(Imf::FLOAT));
    std::vector<float> ao(w * h);
    for (int i = 0; i < w * h; ++i) ao[i] = 0.05f * static_cast<float>(i);
    Imf::FrameBuffer fb;
    fb.insert("AO", floatSlice(ao.data(), w, window));
    const auto path =
        std::filesystem::temp_directory_path() /
        (std::string("aof_stability_far_window_") + std::to_string(::getpid()) + ".exr");
    {
      Imf::OutputFile out(path.c_str(), header);
      out.setFrameBuffer(fb);
      out.writePixels(h);
    }
    const AoImage image = AoImage::read(path);
    std::filesystem::remove(path);
    EXPECT_EQ(image.width, w);
    EXPECT_EQ(image.height, h);
    EXPECT_EQ(image.ao, ao) << "origin " << origin.x << ", " << origin.y;
  }
}

TEST(StabilityReaders, ABufferUriThatIsNoRegularFileIsAClearError) {
  // Found by tests/fuzz/fuzz_scene (ASan): a buffer URI resolving to "/" made tinygltf size the
  // directory by seeking to its end and allocate 2^63 - 1 bytes. A directory, a FIFO (tinygltf
  // opened it to see whether it exists, which blocks) and a missing file are refused by name;
  // a regular file loads.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("aof_stability_buffer_uri_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "a_directory");
  ASSERT_EQ(mkfifo((dir / "a_fifo").c_str(), 0600), 0);
  {
    std::ofstream bin(dir / "tri.bin", std::ios::binary);
    const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    bin.write(reinterpret_cast<const char*>(p), sizeof p);
  }
  auto scene = [&](const std::string& uri) {
    const auto path = dir / "s.gltf";
    std::ofstream(path) << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                     "min": [0, 0, 0], "max": [1, 1, 0]}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "buffers": [{"byteLength": 36, "uri": ")"
                        << uri << R"("}]})";
    return path;
  };
  EXPECT_EQ(Scene::load(scene("tri.bin")).worldGeometry().indices.size(), 3u);
  for (const auto& [uri, why] : {std::pair{"a_directory", "not a regular file"},
                                 {"a_fifo", "not a regular file"},
                                 {".", "not a regular file"},
                                 {"missing.bin", "not found"}}) {
    try {
      Scene::load(scene(uri));
      ADD_FAILURE() << uri << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << uri << ": " << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(StabilityReaders, ChunkOffsetsLongerThanTheFileAreRefused) {
  // The G-buffer seed with its data window rewritten to 1 x 2^25 pixels (within
  // kMaxExrPixels): uncompressed, one line a chunk, its offset table alone would be 256 MiB.
  std::string bytes = withDataWindow(gbufferSeed(), {0, 0, 0, (1 << 25) - 1});
  const size_t compression = bytes.find(std::string("compression\0compression\0", 24));
  ASSERT_NE(compression, std::string::npos);
  bytes[compression + 24 + 4] = 0;  // NO_COMPRESSION
  expectGBufferRefused(bytes, "33554432 chunks' offsets");
}

TEST(StabilityReaders, StructuredAttributesMustEndAtTheirSize) {
  // The G-buffer seed with its channel list's size grown by 16 (OpenEXR would read the list and
  // then 16 bytes of it as the next attribute), then with a string vector whose element claims
  // more than the vector holds.
  const std::string seed = gbufferSeed();
  const std::string chlist("channels\0chlist\0", 16);
  const size_t at = seed.find(chlist);
  ASSERT_NE(at, std::string::npos);
  std::string grown = seed;
  int32_t size;
  std::memcpy(&size, grown.data() + at + chlist.size(), 4);
  const std::string padding(16, '\0');
  grown.insert(at + chlist.size() + 4 + static_cast<size_t>(size), padding);
  size += 16;
  std::memcpy(grown.data() + at + chlist.size(), &size, 4);
  expectGBufferRefused(grown, "channel list that ends before its size");
  // A stringvector attribute put first in the header: one element claiming 1000 bytes of 8.
  std::string vector = seed;
  const std::string attribute = std::string("names\0stringvector\0", 19) +
                                std::string("\x08\0\0\0", 4) + std::string("\xe8\x03\0\0abcd", 8);
  vector.insert(8, attribute);
  expectGBufferRefused(vector, "string vector element that does not fit");
  // A preview of 2^31 x 2^31 pixels in 8 bytes: 4 w h + 8 wraps to exactly 8 in 64 bits.
  std::string preview = seed;
  preview.insert(8, std::string("thumb\0preview\0", 14) + std::string("\x08\0\0\0", 4) +
                        std::string("\0\0\0\x80\0\0\0\x80", 8));
  expectGBufferRefused(preview, "preview image whose pixels are not its size");
}

TEST(StabilityReaders, SeedFilesStillRead) {
  EXPECT_EQ(readFieldExr(kFuzz / "corpus/fuzz_field_exr/Crate.aofield.exr").res,
            glm::ivec3(2, 2, 2));
  EXPECT_EQ(GBuffer::read(kFuzz / "corpus/fuzz_gbuffer_exr/g.exr").pixels(), 48u);
  EXPECT_EQ(AoImage::read(kFuzz / "corpus/fuzz_gbuffer_exr/ao.exr").ao.size(), 48u);
}

TEST(StabilityReaders, HugeDataWindowIsAClearError) {
  // A valid G-buffer header whose data window is rewritten to 65536 x 65536.
  expectGBufferRefused(withDataWindow(gbufferSeed(), {0, 0, 65535, 65535}), "65536x65536");
}

}  // namespace
}  // namespace aof
