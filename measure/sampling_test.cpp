#include "measure/sampling.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace aof::measure {
namespace {

TEST(Sampling, Uniform2IsDeterministicAndUniform) {
  const uint64_t key = streamKey(1, 42);
  EXPECT_EQ(uniform2(key, 7), uniform2(streamKey(1, 42), 7));
  EXPECT_NE(uniform2(key, 7), uniform2(key, 8));
  EXPECT_NE(uniform2(streamKey(1, 42), 0), uniform2(streamKey(1, 43), 0));
  EXPECT_NE(uniform2(streamKey(1, 42), 0), uniform2(streamKey(2, 42), 0));

  constexpr int kDraws = 1 << 18, kBins = 16;
  std::vector<int> bins(kBins * kBins, 0);
  glm::dvec2 sum(0.0);
  for (int s = 0; s < kDraws; ++s) {
    const glm::dvec2 u = uniform2(key, s);
    ASSERT_GE(u.x, 0.0);
    ASSERT_LT(u.x, 1.0);
    ASSERT_GE(u.y, 0.0);
    ASSERT_LT(u.y, 1.0);
    sum += u;
    ++bins[static_cast<int>(u.y * kBins) * kBins + static_cast<int>(u.x * kBins)];
  }
  // Mean of U(0,1): sd 1/sqrt(12 kDraws) = 5.6e-4; 5 sd.
  EXPECT_NEAR(sum.x / kDraws, 0.5, 2.8e-3);
  EXPECT_NEAR(sum.y / kDraws, 0.5, 2.8e-3);
  // Joint 2D histogram: chi-square with 255 degrees of freedom; P(chi2 > 360) < 1e-4.
  const double expected = static_cast<double>(kDraws) / (kBins * kBins);
  double chi2 = 0.0;
  for (int b : bins) chi2 += (b - expected) * (b - expected) / expected;
  EXPECT_LT(chi2, 360.0);
}

TEST(Sampling, StrataTileTheSquareWithOneSamplePerCell) {
  for (int64_t n : {1, 2, 3, 5, 7, 10, 16, 17, 63, 100, 256, 1000}) {
    const Strata strata(n);
    std::vector<glm::dvec2> lo(n), hi(n);
    double area = 0.0;
    for (int64_t s = 0; s < n; ++s) {
      lo[s] = strata.sample(s, {0.0, 0.0});
      hi[s] = strata.sample(s, {1.0, 1.0});
      area += (hi[s].x - lo[s].x) * (hi[s].y - lo[s].y);
      EXPECT_NEAR((hi[s].x - lo[s].x) * (hi[s].y - lo[s].y), 1.0 / n, 1e-12)
          << "n=" << n << " s=" << s;
      if (n >= 16) {
        const double aspect = (hi[s].y - lo[s].y) / (hi[s].x - lo[s].x);
        EXPECT_GT(aspect, 0.66) << "n=" << n;
        EXPECT_LT(aspect, 1.5) << "n=" << n;
      }
    }
    EXPECT_NEAR(area, 1.0, 1e-12);
    // Every probe point of a fine grid lies in exactly one cell.
    constexpr int kProbes = 37;
    for (int j = 0; j < kProbes; ++j)
      for (int i = 0; i < kProbes; ++i) {
        const glm::dvec2 q((i + 0.5) / kProbes, (j + 0.5) / kProbes);
        int cells = 0;
        for (int64_t s = 0; s < n; ++s)
          cells += q.x >= lo[s].x && q.x < hi[s].x && q.y >= lo[s].y && q.y < hi[s].y;
        ASSERT_EQ(cells, 1) << "n=" << n << " probe " << q.x << "," << q.y;
      }
  }
}

TEST(Sampling, CosineHemisphereIsCosineDistributed) {
  // pdf cos(theta) / pi: E[cos] = 2/3, E[cos^2] = 1/2, E[x] = E[y] = 0.
  constexpr int kDraws = 1 << 20;
  const uint64_t key = streamKey(5, 0);
  double sumCos = 0.0, sumCos2 = 0.0, sumX = 0.0, sumY = 0.0;
  for (int s = 0; s < kDraws; ++s) {
    const glm::dvec3 w = cosineHemisphere(uniform2(key, s));
    ASSERT_NEAR(glm::length(w), 1.0, 1e-12);
    ASSERT_GE(w.z, 0.0);
    sumCos += w.z;
    sumCos2 += w.z * w.z;
    sumX += w.x;
    sumY += w.y;
  }
  // sd of cos = sqrt(1/2 - 4/9) = 0.236, of cos^2 = sqrt(1/3 - 1/4) = 0.289, of x = 0.5;
  // over 2^20 draws 5 sd are 1.2e-3, 1.4e-3 and 2.4e-3.
  EXPECT_NEAR(sumCos / kDraws, 2.0 / 3.0, 1.2e-3);
  EXPECT_NEAR(sumCos2 / kDraws, 0.5, 1.4e-3);
  EXPECT_NEAR(sumX / kDraws, 0.0, 2.4e-3);
  EXPECT_NEAR(sumY / kDraws, 0.0, 2.4e-3);
}

TEST(Sampling, StratifiedCosineEstimateIsFarMoreAccurate) {
  // The same 2/3 from 4096 stratified samples: the integrand is smooth, so the error is
  // O(n^-1) rather than n^-1/2 = 3.7e-3 sd.
  constexpr int64_t kN = 4096;
  const Strata strata(kN);
  const uint64_t key = streamKey(9, 3);
  double sum = 0.0;
  for (int64_t s = 0; s < kN; ++s) sum += cosineHemisphere(strata.sample(s, uniform2(key, s))).z;
  EXPECT_NEAR(sum / kN, 2.0 / 3.0, 2e-4);
}

void expectOrthonormalFrame(const glm::dvec3& n) {
  const Frame f(n);
  EXPECT_NEAR(glm::dot(f.t, f.t), 1.0, 1e-12) << n.x << "," << n.y << "," << n.z;
  EXPECT_NEAR(glm::dot(f.b, f.b), 1.0, 1e-12) << n.x << "," << n.y << "," << n.z;
  EXPECT_NEAR(glm::dot(f.t, f.b), 0.0, 1e-12) << n.x << "," << n.y << "," << n.z;
  EXPECT_NEAR(glm::dot(f.t, n), 0.0, 1e-12) << n.x << "," << n.y << "," << n.z;
  EXPECT_NEAR(glm::dot(f.b, n), 0.0, 1e-12) << n.x << "," << n.y << "," << n.z;
  EXPECT_NEAR(glm::length(glm::cross(f.t, f.b) - n), 0.0, 1e-12) << "not right-handed";
  EXPECT_NEAR(glm::length(f.toWorld({0, 0, 1}) - n), 0.0, 1e-15);
}

TEST(Sampling, FrameIsOrthonormalNearThePoles) {
  for (double sign : {1.0, -1.0}) {
    expectOrthonormalFrame({0, 0, sign});
    for (double e : {1e-300, 1e-12, 1e-8, 1e-4, 1e-2}) {
      expectOrthonormalFrame(glm::normalize(glm::dvec3(e, 0, sign)));
      expectOrthonormalFrame(glm::normalize(glm::dvec3(0, -e, sign)));
      expectOrthonormalFrame(glm::normalize(glm::dvec3(e, e, sign)));
    }
  }
  expectOrthonormalFrame({1, 0, 0});
  expectOrthonormalFrame({0, -1, 0});
  const uint64_t key = streamKey(3, 3);
  for (int s = 0; s < 1000; ++s) {
    const glm::dvec2 u = uniform2(key, s);
    const double z = 2 * u.x - 1, r = std::sqrt(1 - z * z), phi = 2 * std::numbers::pi * u.y;
    expectOrthonormalFrame({r * std::cos(phi), r * std::sin(phi), z});
  }
}

}  // namespace
}  // namespace aof::measure
