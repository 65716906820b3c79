#include "bake_gl/cone.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace aof::bake {

Cone toCone(const ConeSums& s) {
  Cone c;
  const double len = glm::length(s.weightedDirection);
  if (std::isfinite(len) && len > 1e-12 * std::max(s.covered, 1e-300)) c.axis = glm::vec3(s.weightedDirection / len);
  const double a = s.covered / (2.0 * std::numbers::pi);
  c.A = std::isfinite(a) ? static_cast<float>(std::clamp(a, 0.0, 1.0)) : 0.0f;
  return c;
}

bool isInterior(const ConeSums& s) { return s.backFacing > 2.0 * std::numbers::pi; }

}  // namespace aof::bake
