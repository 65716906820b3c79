// The sampling pieces of the ray-traced ground truth: a counter-based hash for per-pixel
// random numbers, an N-cell stratification of the unit square, the cosine-weighted
// hemisphere mapping and an orthonormal basis around a normal.  All are pure functions of
// their arguments, so a pixel's samples do not depend on which thread draws them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <glm/glm.hpp>

namespace aof::measure {

// The splitmix64 output function (Steele, Lea & Flood 2014, "Fast splittable pseudorandom
// number generators"): a bijection on 64-bit words that passes BigCrush as the output of
// a Weyl sequence.
inline uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

inline constexpr uint64_t kGolden64 = 0x9E3779B97F4A7C15ull;  // 2^64 / golden ratio, odd

// The key of one random stream, e.g. (seed, pixel index).  Mixing `a` before combining
// keeps nearby (a, b) pairs from producing overlapping Weyl sequences.
inline uint64_t streamKey(uint64_t a, uint64_t b) {
  return mix64(mix64(a + kGolden64) ^ (b * kGolden64));
}

// Element `counter` of stream `key`: two uniforms in [0, 1) with 32 bits each.
inline glm::dvec2 uniform2(uint64_t key, uint64_t counter) {
  const uint64_t h = mix64(key + (counter + 1) * kGolden64);
  constexpr double k2to32 = 1.0 / 4294967296.0;
  return {static_cast<double>(h >> 32) * k2to32, static_cast<double>(h & 0xFFFFFFFFull) * k2to32};
}

// [0, 1)^2 cut into exactly n cells of area 1/n, each holding one jittered sample: k =
// round(sqrt(n)) rows, row j of height c_j / n split into c_j equal columns, where the c_j
// are floor(n / k) or one more.  The cells are nearly square for every n, not only for
// perfect squares.  Equal-probability strata with one sample each never have more variance
// than n independent samples: Var = Var_MC - (1/n^2) sum_j (mu_j - mu)^2 (e.g. Owen,
// "Monte Carlo theory, methods and examples", ch. 8.4), which is why the binomial standard
// error the truth reports is a conservative bound.
class Strata {
 public:
  explicit Strata(int64_t n)
      : n_(n),
        rows_(std::max<int64_t>(1, std::llround(std::sqrt(static_cast<double>(n))))),
        narrow_(n / rows_),
        wide_(n % rows_) {}

  int64_t size() const { return n_; }

  // Sample `s` in [0, n) with jitter `xi` in [0, 1)^2.
  glm::dvec2 sample(int64_t s, const glm::dvec2& xi) const {
    // The first `wide_` rows have narrow_ + 1 columns, the others narrow_.
    const int64_t wideSamples = wide_ * (narrow_ + 1);
    int64_t columns, first;
    if (s < wideSamples) {
      columns = narrow_ + 1;
      first = s - s % columns;
    } else {
      columns = narrow_;
      first = s - (s - wideSamples) % columns;
    }
    const int64_t column = s - first;
    return {(static_cast<double>(column) + xi.x) / static_cast<double>(columns),
            (static_cast<double>(first) + static_cast<double>(columns) * xi.y) /
                static_cast<double>(n_)};
  }

 private:
  int64_t n_, rows_, narrow_, wide_;
};

// Malley's method: a uniform point on the unit disc lifted to the hemisphere is cosine
// distributed, pdf cos(theta) / pi.  u picks the squared radius, v the angle; z is the normal.
inline glm::dvec3 cosineHemisphere(const glm::dvec2& uv) {
  const double r = std::sqrt(uv.x), phi = 2.0 * std::numbers::pi * uv.y;
  return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0, 1.0 - uv.x))};
}

// A right-handed orthonormal frame (t, b, n) for a unit n: Duff, Burgess, Christensen, Hery,
// Kensler, Liani & Villemin 2017, "Building an Orthonormal Basis, Revisited" (JCGT 6(1)),
// listing 3.  It divides by 1 + |n.z| >= 1, so it stays accurate near n = -z, where
// Frisvad's 2012 construction divides by 1 + n.z -> 0; it is discontinuous only where n.z
// changes sign, which no caller here depends on.
struct Frame {
  glm::dvec3 t, b, n;

  explicit Frame(const glm::dvec3& normal) : n(normal) {
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z);
    const double c = n.x * n.y * a;
    t = {1.0 + sign * n.x * n.x * a, sign * c, -sign * n.x};
    b = {c, sign + n.y * n.y * a, -n.y};
  }

  glm::dvec3 toWorld(const glm::dvec3& v) const { return v.x * t + v.y * b + v.z * n; }
};

}  // namespace aof::measure
