// The cubemap a voxel renders: six 90-degree faces, each an N x N grid of texels whose
// directions and exact solid angles are tabulated once per N.
#pragma once

#include <array>
#include <vector>

#include <glm/glm.hpp>

namespace aof::bake {

// A face's camera frame: it looks along `forward`; texel column i runs along `right`, GL row j
// (row 0 at the bottom, as glReadPixels returns it) along `up`.  right x up = -forward, so
// every face view is a proper rotation and GL's front-face winding is preserved.
struct CubeFace {
  glm::dvec3 forward, right, up;
};
const std::array<CubeFace, 6>& cubeFaces();

// Solid angle of the face region [x0, x1] x [y0, y1] of the face at distance 1, in face
// coordinates [-1, 1]^2:  F(x1,y1) - F(x0,y1) - F(x1,y0) + F(x0,y0),
// F(x, y) = atan2(x y, sqrt(x^2 + y^2 + 1)).
double faceRegionSolidAngle(double x0, double y0, double x1, double y1);

class CubemapTable {
 public:
  explicit CubemapTable(int n);
  int size() const { return n_; }
  // Per texel of one face (row-major, j * n + i): solid angle, the same on every face.
  double solidAngle(int i, int j) const { return solidAngle_[static_cast<size_t>(j) * n_ + i]; }
  // Unit direction of texel (i, j) on `face`.
  const glm::dvec3& direction(int face, int i, int j) const {
    return directions_[(static_cast<size_t>(face) * n_ + j) * n_ + i];
  }

 private:
  int n_;
  std::vector<double> solidAngle_;
  std::vector<glm::dvec3> directions_;
};

}  // namespace aof::bake
