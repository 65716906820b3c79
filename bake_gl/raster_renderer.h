// The fast bake path (--method raster): a batch of voxels' six faces rendered in one draw
// into an atlas; triangles culled per face on the CPU at cluster granularity before they
// reach the rasteriser; the mesh welded on position and simplified (meshoptimizer) into
// levels, a level chosen per voxel and per cell of a 4^3 grid over the object so that its
// error, seen from the voxel at the cell's nearest point, stays under `lodErrorTexels` of a
// cubemap texel; the reduction to cone sums in a compute shader, so only five numbers per
// voxel are read back, after the next batch has been culled on the CPU while GL drew this one.
// Back faces: for a voxel outside every closed, outward-facing component of the mesh (its
// winding number along a ray, counted only when no crossing is near an edge), the back faces
// of those components are not drawn, since none of them can be the nearest surface there;
// voxels inside one (bakeField does not send those), or where the ray cannot tell, see
// everything.
// A cluster whose bounding sphere lies inside one face's frustum is projected into that face's
// tile alone; otherwise each vertex gets its six faces' outcodes (face_clip.h) and the
// triangles their faces without branches, before the few left are tested against samples.
// Samples: a triangle whose projection cannot cover a texel centre of its tile (its box holds
// none, or holds a few that each lie outside one of its edges, with a margin for GL's rounding
// and snapping, from its GL_SUBPIXEL_BITS) is not drawn either.  Both leave every texel, so
// every sum, as the full draw has it.
// On llvmpipe the cost is the rasteriser's front end per submitted triangle (vertex shading,
// setup and binning run on the calling thread), so what matters is how many (triangle, face)
// pairs reach GL: RasterStats counts them.
#pragma once

#include <memory>

#include "bake_gl/cone_renderer.h"
#include "base/triangle_mesh.h"
#include "gl/context.h"

namespace aof::bake {

struct RasterStats {
  size_t trianglesSubmitted = 0;       // (triangle, face) pairs that reached GL
  size_t trianglesNaive = 0;           // what six full draws per voxel would have submitted
  size_t voxelsCullingBackFaces = 0;   // voxels outside every closed component
  size_t clustersBackFacing = 0;       // (cluster, face) pairs skipped whole by their normal cone
  size_t trianglesWithoutSamples = 0;  // (triangle, face) pairs dropped as covering no sample
  size_t clustersInOneFace = 0;        // clusters tested in their sole face's tile only
};

// What the raster path culls beyond the face frusta (each keeps the field as it is; off only
// to measure what it saves).
struct RasterCulling {
  bool backFaces = true;   // closed components' back faces, for voxels outside them
  bool cones = true;       // with backFaces: whole clusters by their normal cones first
  bool sampleless = true;  // triangles whose projection holds no texel centre
  bool edges = true;       // with sampleless: also those whose few centres lie outside an edge
  // Not a cull: a cluster whose bounding sphere lies inside one face's frustum is projected
  // into that face alone, without the six faces' outcodes (the same triangles either way).
  bool soleFace = true;
};

// The margin of the sample test, in tile pixels, for a GL with this GL_SUBPIXEL_BITS: 1/64 on
// llvmpipe (8 bits) and wherever there are 7 or more, 1/8 at the 4 bits GL allows (or when GL
// reports fewer): a wider margin only drops fewer triangles.
float sampleMarginPixels(int subpixelBits);

std::unique_ptr<ConeRenderer> makeRasterRenderer(gl::Context& ctx, const TriangleMesh& object,
                                                 int cube, double lodErrorTexels,
                                                 RasterStats* stats = nullptr,
                                                 RasterCulling culling = {});

}  // namespace aof::bake
