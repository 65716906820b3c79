// Bakes one object's AO field: a cone per voxel centre from the chosen method, then the
// interior fix-up and the boundary treatment.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string_view>

#include "base/field.h"
#include "base/triangle_mesh.h"
#include "bake_gl/worker_pool.h"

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
  Method method = Method::Naive;
  double lodErrorTexels = 0.5;  // raster: coarser meshes where their error stays under this
};

struct FieldBakeResult {
  FieldVolume field;
  size_t interiorVoxels = 0;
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
