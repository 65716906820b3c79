// What one voxel's cubemap says about the object: sums over covered texels, and the cone
// they reduce to.
#pragma once

#include <glm/glm.hpp>

namespace aof::bake {

struct ConeSums {
  glm::dvec3 weightedDirection{0.0};  // sum over covered texels of solid angle * direction
  double covered = 0.0;               // covered solid angle (steradians), front and back faces
  double backFacing = 0.0;            // the part of `covered` where a back face is nearest

  void add(const ConeSums& o) {
    weightedDirection += o.weightedDirection;
    covered += o.covered;
    backFacing += o.backFacing;
  }
};

struct Cone {
  glm::vec3 axis{0.0f};  // unit, or zero when nothing is seen
  float A = 0.0f;        // covered / 2 pi, clamped to [0, 1]
};

// axis = normalised weighted mean direction, A = covered / (2 pi) clamped; never NaN.
Cone toCone(const ConeSums& s);

// What a point inside closed geometry sees: the whole sphere, every nearest surface a back
// face (what a voxel proven inside gets without a render; isInterior holds).
ConeSums insideClosedGeometry();

// A voxel whose nearest surface is a back face over more than half the sphere is inside
// closed geometry (a single open sheet seen from behind covers at most half).
bool isInterior(const ConeSums& s);

}  // namespace aof::bake
