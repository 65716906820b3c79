// What one voxel's cubemap says about the object: sums over covered texels, and the cone
// they reduce to.
#pragma once

#include <glm/glm.hpp>

namespace aof::bake {

// Where a front face and a back face lie at the same distance from the eye, to within this
// fraction of it (a double-sided sheet modelled as two coincident triangles of opposite
// winding), the front face counts as the nearest surface: the sheet is a surface seen from
// either side, not a way into closed geometry, so no method calls the voxel interior for it.
// GL renders raise back faces' linear depth by it (shaders/cube_coverage.frag); the raycast
// method takes a front face that close behind a back-face hit (RayScene::nearest).  2^-12:
// llvmpipe's depth interpolation over the raster method's 1024-pixel atlas strays by up to
// about 2^-13 of the depth on a sheet seen edge-on (RasterBake.CoincidentOppositeFaces...).
inline constexpr double kCoincidentFaces = 1.0 / 4096.0;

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
