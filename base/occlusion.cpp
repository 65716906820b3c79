#include "base/occlusion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace aof {

double coneOcclusion(double A, double cosB) {
  if (!std::isfinite(A) || !std::isfinite(cosB)) return 0.0;
  return std::clamp(A, 0.0, 1.0) * std::max(0.0, std::min(1.0, cosB));
}

double capOcclusion(double A, double cosB) {
  if (!std::isfinite(A) || !std::isfinite(cosB)) return 0.0;
  A = std::clamp(A, 0.0, 1.0);
  cosB = std::clamp(cosB, -1.0, 1.0);
  const double cosS = 1.0 - A;
  const double sin2S = A * (2.0 - A);  // 1 - cos^2 s
  const double sinS = std::sqrt(sin2S);
  const double sinB = std::sqrt(std::max(0.0, 1.0 - cosB * cosB));
  // b + s <= pi/2  <=>  cos b >= sin s (both angles in [0, pi]).
  if (cosB >= sinS) return std::clamp(sin2S * cosB, 0.0, 1.0);
  // b - s >= pi/2  <=>  cos b <= -sin s.
  if (cosB <= -sinS) return 0.0;
  // Partial: here sin b > 0 (|cos b| < sin s <= 1) and, unless s = pi/2, x > 0.
  const double x = cosS / sinS;  // cot s
  const double y = std::clamp(-x * cosB / sinB, -1.0, 1.0);
  const double root = std::sqrt(std::max(0.0, 1.0 - y * y));
  const double e = (cosB * std::acos(y) - x * sinB * root) * sin2S + std::atan2(sinB * root, x);
  return std::clamp(e / std::numbers::pi, 0.0, 1.0);
}

double occlusion(OcclusionModel model, double A, double cosB) {
  return model == OcclusionModel::Cone ? coneOcclusion(A, cosB) : capOcclusion(A, cosB);
}

}  // namespace aof
