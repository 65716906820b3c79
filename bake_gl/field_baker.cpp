#include "bake_gl/field_baker.h"

#include <chrono>
#include <mutex>

#include "bake_gl/field_fixup.h"
#include "bake_gl/naive_renderer.h"
#include "bake_gl/raster_renderer.h"
#include "bake_gl/raycast_renderer.h"

namespace aof::bake {

std::string_view toString(Method m) {
  switch (m) {
    case Method::Raster: return "raster";
    case Method::Naive: return "naive";
    case Method::Raycast: return "raycast";
  }
  return "raster";
}

std::string methodNames() { return "raster, naive, raycast"; }

std::optional<Method> parseMethod(std::string_view s) {
  if (s == "raster") return Method::Raster;
  if (s == "naive") return Method::Naive;
  if (s == "raycast") return Method::Raycast;
  return std::nullopt;
}

FieldBakeResult bakeField(GlWorkerPool& pool, const FieldBakeRequest& req, const std::function<void(size_t)>& progress,
                          const std::atomic<bool>* cancel) {
  const auto start = std::chrono::steady_clock::now();
  FieldBakeResult result;
  FieldVolume& f = result.field;
  f.res = req.res;
  f.box = req.box;
  f.cube = req.cube;
  f.boundary = req.boundary;
  f.method = std::string(toString(req.method));
  f.voxels.assign(f.voxelCount(), glm::vec4(0.0f));

  std::vector<glm::dvec3> centres(f.voxelCount());
  for (int z = 0; z < f.res.z; ++z)
    for (int y = 0; y < f.res.y; ++y)
      for (int x = 0; x < f.res.x; ++x) centres[f.index(x, y, z)] = f.voxelCenter(x, y, z);
  std::vector<ConeSums> sums(f.voxelCount());

  // Voxels go out in fixed chunks; a voxel's result depends only on its own centre, so the
  // output is the same whichever worker takes which chunk.
  constexpr size_t kChunk = 32;
  std::atomic<size_t> next{0};
  std::mutex progressMutex;
  pool.run([&](gl::Context& ctx, int) {
    ctx.makeCurrent();
    std::unique_ptr<ConeRenderer> renderer;
    switch (req.method) {
      case Method::Naive: renderer = makeNaiveRenderer(ctx, *req.object, req.cube); break;
      case Method::Raster: renderer = makeRasterRenderer(ctx, *req.object, req.cube, req.lodErrorTexels); break;
      case Method::Raycast: renderer = makeRaycastRenderer(*req.object, req.cube); break;
    }
    for (;;) {
      if (cancel && cancel->load()) throw Cancelled();
      const size_t begin = next.fetch_add(kChunk);
      if (begin >= centres.size()) break;
      const size_t count = std::min(kChunk, centres.size() - begin);
      renderer->render(std::span(centres).subspan(begin, count), std::span(sums).subspan(begin, count));
      if (progress) {
        std::lock_guard lock(progressMutex);
        progress(count);
      }
    }
  });

  std::vector<uint8_t> interior(f.voxelCount());
  for (size_t i = 0; i < f.voxelCount(); ++i) {
    const Cone c = toCone(sums[i]);
    f.voxels[i] = glm::vec4(c.axis, c.A);
    interior[i] = isInterior(sums[i]) ? 1 : 0;
    result.interiorVoxels += interior[i];
  }
  fixInteriorVoxels(f, interior);
  applyBoundary(f);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace aof::bake
