// The G-buffer of scenes/sphere_plane computed in closed form (no GL): each pixel's ray
// against the exact sphere and the ground quad, for the truth tests.
#pragma once

#include <glm/glm.hpp>

#include "base/gbuffer.h"

namespace aof::measure {

struct SpherePlane {
  glm::dvec3 centre{0.0, 2.0, 0.0};
  double radius = 1.0;
  double groundHalfSize = 20.0;  // the quad y = 0, |x|, |z| <= this
  uint32_t sphereNode = 0, groundNode = 1;

  // Closed form for a ground point not shadowed from the sphere: r^2 h / d^3
  // (docs/truth.md; the cap is wholly above the horizon because the sphere is).
  double groundOcclusion(const glm::dvec3& p) const;
};

GBuffer sphereOverPlaneGBuffer(const Camera& camera, const SpherePlane& shapes);

}  // namespace aof::measure
