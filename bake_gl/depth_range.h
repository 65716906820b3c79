// Near and far planes for a cubemap rendered from `eye`: far just beyond the farthest corner
// of the object's bounds, near a fixed fraction of it.  Scale-free, so the same relative
// precision holds from millimetre to kilometre objects; geometry nearer than `near` (a
// voxel centre within 1e-5 of the object's extent from a surface) is clipped.
#pragma once

#include <algorithm>
#include <cmath>

#include "base/box.h"

namespace aof::bake {

struct DepthRange {
  double nearPlane, farPlane;
};

inline DepthRange depthRangeFor(const Box& bounds, const glm::dvec3& eye) {
  double far2 = 0.0;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 c{(i & 1) ? bounds.max.x : bounds.min.x, (i & 2) ? bounds.max.y : bounds.min.y,
                       (i & 4) ? bounds.max.z : bounds.min.z};
    far2 = std::max(far2, glm::dot(c - eye, c - eye));
  }
  const double extent = std::max(glm::length(bounds.size()), 1e-30);
  const double farPlane = std::sqrt(far2) * 1.01 + extent * 1e-3;
  return {farPlane * 1e-5, farPlane};
}

}  // namespace aof::bake
