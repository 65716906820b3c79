#include "base/occlusion.h"

#include <cmath>
#include <numbers>

#include <limits>

#include <gtest/gtest.h>
#include <glm/glm.hpp>

namespace aof {
namespace {

// Numerical integration of (1/pi) * integral over the cap of max(0, n . w) dw, in the cap's
// own frame (axis z, normal tilted by b in the xz plane).
double integrateCap(double A, double b, int steps = 600) {
  const double s = std::acos(1.0 - A);
  const glm::dvec3 n(std::sin(b), 0.0, std::cos(b));
  double sum = 0.0;
  for (int i = 0; i < steps; ++i) {
    const double theta = (i + 0.5) * s / steps;
    for (int j = 0; j < 2 * steps; ++j) {
      const double phi = (j + 0.5) * std::numbers::pi / steps;
      const glm::dvec3 w(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                         std::cos(theta));
      sum += std::max(0.0, glm::dot(n, w)) * std::sin(theta) * (s / steps) *
             (std::numbers::pi / steps);
    }
  }
  return sum / std::numbers::pi;
}

TEST(Occlusion, CapMatchesNumericalIntegration) {
  for (double A : {0.02, 0.1, 0.3, 0.5, 0.8, 0.97})
    for (double bDeg : {0.0, 20.0, 50.0, 80.0, 95.0, 120.0, 150.0}) {
      const double b = bDeg * std::numbers::pi / 180.0;
      EXPECT_NEAR(capOcclusion(A, std::cos(b)), integrateCap(A, b, 300), 2e-4)
          << "A=" << A << " b=" << bDeg;
    }
}

TEST(Occlusion, CapClosedFormsAtTheLimits) {
  // small cap above the horizon: sin^2 s cos b
  EXPECT_NEAR(capOcclusion(0.1, 0.6), 0.1 * 1.9 * 0.6, 1e-12);
  // full hemisphere: (1 + cos b) / 2
  for (double c : {-1.0, -0.5, 0.0, 0.3, 1.0})
    EXPECT_NEAR(capOcclusion(1.0, c), 0.5 * (1 + c), 1e-9) << c;
  EXPECT_EQ(capOcclusion(0.0, 1.0), 0.0);
  EXPECT_EQ(capOcclusion(0.3, -1.0), 0.0);
}

TEST(Occlusion, CapIsContinuousAcrossTheHorizonCases) {
  for (double A : {0.05, 0.4, 0.9}) {
    const double sinS = std::sqrt(A * (2 - A));
    for (double edge : {sinS, -sinS})
      EXPECT_NEAR(capOcclusion(A, edge + 1e-9), capOcclusion(A, edge - 1e-9), 1e-6);
  }
}

TEST(Occlusion, NeverNaNAndBounded) {
  for (double A : {-1.0, 0.0, 1e-12, 0.5, 1.0 - 1e-12, 1.0, 2.0, std::nan("")})
    for (double c : {-2.0, -1.0, -1e-12, 0.0, 1e-12, 0.7, 1.0, 2.0, std::nan(""),
                     std::numeric_limits<double>::infinity()}) {
      for (double o : {capOcclusion(A, c), coneOcclusion(A, c)}) {
        EXPECT_TRUE(std::isfinite(o));
        EXPECT_GE(o, 0.0);
        EXPECT_LE(o, 1.0);
      }
    }
}

}  // namespace
}  // namespace aof
