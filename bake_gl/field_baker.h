// Bakes one object's AO field: a cone per voxel centre from the chosen method, then the
// interior fix-up and the boundary treatment.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string_view>

#include "bake_gl/raster_renderer.h"
#include "bake_gl/worker_pool.h"
#include "base/field.h"
#include "base/triangle_mesh.h"

namespace aof::bake {

enum class Method { Raster, Naive, Raycast };
std::string_view toString(Method m);
std::optional<Method> parseMethod(std::string_view s);
std::string methodNames();  // "naive, raster, ..." for help and error messages

struct FieldBakeRequest {
  const TriangleMesh* object = nullptr;  // object space
  glm::ivec3 res{16};
  Box box;
  int cube = 32;
  Boundary boundary = Boundary::Fade;
  Method method = Method::Raster;
  double lodErrorTexels = 0.5;  // raster: coarser meshes where their error stays under this
  // raster: RasterCulling (raster_renderer.h); off only to measure what each saves
  bool cullBackFaces = true;
  bool cullCones = true;
  bool cullSampleless = true;
  bool cullEdges = true;
  // Any method: voxels the winding number proves inside the object's closed geometry
  // (winding.h) are not rendered but read as insideClosedGeometry() (cone.h), interior.
  bool cullInterior = true;
  // Adaptive refinement, any method: voxels are rendered on a lattice of stride 4, then 2,
  // then 1; a voxel between lattice points whose corners' sums (covered, back-facing and
  // weighted direction, over 2 pi) all lie within this of each other, and whose distance to
  // the surface is at least the stride (a lower bound from bounding spheres), is interpolated
  // from them instead of rendered.  0 renders every voxel.
  double refineTolerance = 0.0;
};

struct FieldBakeResult {
  FieldVolume field;
  size_t interiorVoxels = 0;
  size_t provenInteriorVoxels = 0;  // of those, proven inside and not rendered (cullInterior)
  size_t renderedVoxels = 0;        // the rest were interpolated (refineTolerance) or proven inside
  RasterStats raster;               // the raster method's triangle counts
  double seconds = 0.0;
};

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("bake cancelled") {}
};

// `progress` receives voxel counts as chunks finish (from worker threads, serialised).
// `cancel`, when set, stops the bake between chunks by throwing Cancelled.
FieldBakeResult bakeField(GlWorkerPool& pool, const FieldBakeRequest& request,
                          const std::function<void(size_t)>& progress = {},
                          const std::atomic<bool>* cancel = nullptr);

}  // namespace aof::bake
