// The engine's kernel pieces against the project's reference math: the cap and cone models
// over the whole (A, cos b) square, the normal packing, and the receiver classes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "base/occlusion.h"
#include "spu_sim/normal_packing.h"
#include "spu_sim/occlusion_kernel.h"
#include "spu_sim/receiver_classes.h"
#include "spu_sim/simd.h"

namespace aof::spu {
namespace {

// Largest |kernel - reference| over an n x n grid of (A, cos b) in [0, 1] x [-1, 1].
template <class Kernel>
double worstOverTheSquare(int n, Kernel&& kernel, double (*reference)(double, double)) {
  NativeMachine m;
  const MathConstants<NativeMachine> k(m);
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    const float A = static_cast<float>(i) / (n - 1);
    for (int j = 0; j < n; j += 4) {
      float c[4];
      for (int l = 0; l < 4; ++l)
        c[l] = -1.0f + 2.0f * static_cast<float>(std::min(j + l, n - 1)) / (n - 1);
      const auto o =
          NativeMachine::lanes(kernel(m, k, m.splats(A), m.constF4(c[0], c[1], c[2], c[3])));
      for (int l = 0; l < 4; ++l) worst = std::max(worst, std::abs(o[l] - reference(A, c[l])));
    }
  }
  return worst;
}

TEST(OcclusionKernel, CapIsWithin1e4OfTheClosedFormOverTheWholeSquare) {
  const double worst = worstOverTheSquare(
      2001, [](auto& m, auto& k, auto A, auto c) { return capOcclusionKernel(m, k, A, c); },
      capOcclusion);
  RecordProperty("cap_max_error", std::to_string(worst));
  std::printf("cap kernel: max |error| %.3g over a 2001 x 2001 grid\n", worst);
  EXPECT_LT(worst, 1e-4);
}

TEST(OcclusionKernel, CapAtTheCaseBoundariesAndCorners) {
  NativeMachine m;
  const MathConstants<NativeMachine> k(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    // cos b = +-sin s, where the cases meet, nudged either way; and the corners.
    const double A = i < 4 ? (i & 1) : u(rng);
    const double sinS = std::sqrt(A * (2 - A));
    const double nudge = (u(rng) - 0.5) * 1e-3;
    const double c =
        i < 4 ? ((i & 2) ? 1.0 : -1.0) : std::clamp((i % 2 ? sinS : -sinS) + nudge, -1.0, 1.0);
    const auto o =
        NativeMachine::lanes(capOcclusionKernel(m, k, m.splats(float(A)), m.splats(float(c))));
    EXPECT_FALSE(std::isnan(o[0]));
    worst = std::max(worst, std::abs(o[0] - capOcclusion(float(A), float(c))));
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(OcclusionKernel, ScheduledCapHasTheSameBitsAsThePlainStatement) {
  // The scheduled kernel reorders the plain one's operations; on the counting machine (the
  // same native values) and natively, every lane must come out identical.
  NativeMachine m;
  const MathConstants<NativeMachine> k(m);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> a(-0.05f, 1.05f), c(-1.05f, 1.05f);
  for (int i = 0; i < 200000; ++i) {
    const auto A =
        m.constF4(a(rng), a(rng), i % 7 == 0 ? 0.0f : a(rng), i % 11 == 0 ? 1.0f : a(rng));
    const auto cosB =
        m.constF4(c(rng), c(rng), i % 5 == 0 ? 1.0f : c(rng), i % 3 == 0 ? -1.0f : c(rng));
    const auto x = NativeMachine::lanes(m.asU4(capOcclusionKernel(m, k, A, cosB)));
    const auto y = NativeMachine::lanes(m.asU4(capOcclusionKernelPlain(m, k, A, cosB)));
    ASSERT_EQ(x, y) << "at sample " << i;
  }
  CountingMachine counting;
  const MathConstants<CountingMachine> kc(counting);
  counting.reset();
  capOcclusionKernel(counting, kc, counting.splats(0.5f), counting.splats(0.25f));
  const InstructionCounts scheduled = counting.counts();
  counting.reset();
  capOcclusionKernelPlain(counting, kc, counting.splats(0.5f), counting.splats(0.25f));
  const InstructionCounts plain = counting.counts();
  EXPECT_LE(scheduled.instructions(), plain.instructions());
  EXPECT_LE(scheduled.drainedCycles, plain.drainedCycles);
}

TEST(OcclusionKernel, ConeMatchesTheClosedForm) {
  const double worst = worstOverTheSquare(
      401, [](auto& m, auto& k, auto A, auto c) { return coneOcclusionKernel(m, k, A, c); },
      coneOcclusion);
  EXPECT_LT(worst, 1e-6);
}

TEST(NormalPacking, OctahedralRoundTripIsWithin5e5Radians) {
  NativeMachine m;
  const MathConstants<NativeMachine> k(m);
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  double worst = 0;
  std::vector<std::array<double, 3>> normals = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                                {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  for (int i = 0; i < 40000; ++i) normals.push_back({g(rng), g(rng), g(rng)});
  for (std::size_t i = 0; i + 4 <= normals.size(); i += 4) {
    std::uint32_t w[4];
    for (int l = 0; l < 4; ++l)
      w[l] = encodeOctahedral(normals[i + l][0], normals[i + l][1], normals[i + l][2]);
    const Vec3<NativeMachine> n =
        decodeOctahedral(m, k, m.splats(1.0f / kSnorm16Max), m.constU4(w[0], w[1], w[2], w[3]));
    const auto x = NativeMachine::lanes(n.x), y = NativeMachine::lanes(n.y),
               z = NativeMachine::lanes(n.z);
    for (int l = 0; l < 4; ++l) {
      const auto& a = normals[i + l];
      const double len = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      const double dot = (a[0] * x[l] + a[1] * y[l] + a[2] * z[l]) / len;
      const double decodedLength =
          std::sqrt(double(x[l]) * x[l] + double(y[l]) * y[l] + double(z[l]) * z[l]);
      worst = std::max(worst, std::acos(std::clamp(dot / decodedLength, -1.0, 1.0)));
      EXPECT_NEAR(decodedLength, 1.0, 1e-6);
    }
  }
  std::printf("octahedral normals: max angular error %.3g rad\n", worst);
  EXPECT_LT(worst, 5e-5);
}

TEST(ReceiverClasses, NestedSubtreesBecomeRanges) {
  // Nodes 0..7: field 0 owns {1, 2, 3, 4}, field 1 (nested) {3, 4}, field 2 {6}.
  const std::vector<std::vector<std::uint8_t>> sets = {
      {0, 1, 1, 1, 1, 0, 0, 0}, {0, 0, 0, 1, 1, 0, 0, 0}, {0, 0, 0, 0, 0, 0, 1, 0}};
  const ReceiverClasses c = receiverClasses(sets, 8);
  for (std::size_t f = 0; f < sets.size(); ++f)
    for (std::uint32_t node = 0; node < 10; ++node) {
      const std::uint16_t cls = c.classOf(node);
      const bool own = node < 8 && sets[f][node];
      EXPECT_EQ(own, c.ownRange[f].first <= cls && cls <= c.ownRange[f].last)
          << "field " << f << " node " << node;
    }
  EXPECT_EQ(c.classOf(0), c.classOf(7));  // in no field: one class
  EXPECT_EQ(c.classOf(0), c.classOf(1000));
  EXPECT_EQ(c.classOf(3), c.classOf(4));
}

TEST(ReceiverClasses, SetsThatCannotBeRangesAreRefused) {
  // Overlapping sets can still be ranges ({0,1} and {1,2}: classes 1-2 and 2-3), but
  // three that overlap in a cycle cannot.
  EXPECT_NO_THROW(receiverClasses(std::vector<std::vector<std::uint8_t>>{{1, 1, 0}, {0, 1, 1}}, 3));
  const std::vector<std::vector<std::uint8_t>> cycle = {{1, 1, 0}, {0, 1, 1}, {1, 0, 1}};
  EXPECT_THROW(receiverClasses(cycle, 3), std::invalid_argument);
}

}  // namespace
}  // namespace aof::spu
