// The decal's object seen from the front of its plane with a parallel projection: per
// height-map texel the object's top and bottom surface heights above the plane.  The
// object is taken as solid between them (a column), which is exact for anything without
// overhangs inside one texel's column.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "base/decal.h"
#include "base/triangle_mesh.h"
#include "gl/context.h"

namespace aof::bake {

struct HeightField {
  glm::ivec2 res{0};
  // Per texel, s fastest: heights in units of the decal's height (w), valid where covered.
  std::vector<float> top, bottom;
  std::vector<uint8_t> covered;
  size_t index(int x, int y) const { return static_cast<size_t>(y) * res.x + x; }
};

// Renders `world` (world space) over `frame`'s rectangle (world space) at `res` texels.
HeightField renderHeightField(gl::Context& ctx, const TriangleMesh& world, const DecalFrame& frame,
                              glm::ivec2 res);

}  // namespace aof::bake
