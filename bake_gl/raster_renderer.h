// The fast bake path (--method raster): a batch of voxels' six faces rendered in one draw
// into an atlas; triangles culled per face on the CPU at cluster granularity before they
// reach the rasteriser; a coarser mesh (meshoptimizer) for voxels far enough away that its
// error stays under `lodErrorTexels` of a cubemap texel; the reduction to cone sums in a
// compute shader, so only five numbers per voxel are read back.
#pragma once

#include <memory>

#include "base/triangle_mesh.h"
#include "bake_gl/cone_renderer.h"
#include "gl/context.h"

namespace aof::bake {

struct RasterStats {
  size_t trianglesSubmitted = 0;  // (triangle, face) pairs that reached GL
  size_t trianglesNaive = 0;      // what six full draws per voxel would have submitted
};

std::unique_ptr<ConeRenderer> makeRasterRenderer(gl::Context& ctx, const TriangleMesh& object, int cube,
                                                 double lodErrorTexels, RasterStats* stats = nullptr);

}  // namespace aof::bake
