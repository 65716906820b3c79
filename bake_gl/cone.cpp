#include "bake_gl/cone.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace aof::bake {

Cone toCone(const ConeSums& s) {
  Cone c;
  const double len = glm::length(s.weightedDirection);
  // Directions that cancel to float noise (a voxel enclosed on all sides) have no axis.
  if (std::isfinite(len) && len > 1e-5 * s.covered && len > 0.0)
    c.axis = glm::vec3(s.weightedDirection / len);
  const double a = s.covered / (2.0 * std::numbers::pi);
  c.A = std::isfinite(a) ? static_cast<float>(std::clamp(a, 0.0, 1.0)) : 0.0f;
  return c;
}

ConeSums insideClosedGeometry() {
  return {glm::dvec3(0.0), 4.0 * std::numbers::pi, 4.0 * std::numbers::pi};
}

// Exactly half (a voxel centre on a face of a closed mesh sees its back faces over exactly
// one hemisphere) must not flip with float noise: the margin (1e-4 of 2 pi, a fraction of a
// texel up to cube 128) makes such voxels consistently exterior (docs/stability.md).
bool isInterior(const ConeSums& s) {
  return s.backFacing > 2.0 * std::numbers::pi * (1.0 + 1e-4);
}

}  // namespace aof::bake
