#include "bake_gl/field_baker.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <mutex>
#include <numbers>
#include <numeric>

#include "bake_gl/field_fixup.h"
#include "bake_gl/morton.h"
#include "bake_gl/naive_renderer.h"
#include "bake_gl/raster_renderer.h"
#include "bake_gl/raycast_renderer.h"
#include "bake_gl/winding.h"

namespace aof::bake {

std::string_view toString(Method m) {
  switch (m) {
    case Method::Raster:
      return "raster";
    case Method::Naive:
      return "naive";
    case Method::Raycast:
      return "raycast";
  }
  return "raster";
}

std::string methodNames() {
  return "raster, naive, raycast";
}

std::optional<Method> parseMethod(std::string_view s) {
  if (s == "raster") return Method::Raster;
  if (s == "naive") return Method::Naive;
  if (s == "raycast") return Method::Raycast;
  return std::nullopt;
}

namespace {

// Per voxel centre: 1 where the winding number of the object's closed components proves it
// inside one.  Its cubemap would show their back faces, or geometry nested in them, and the
// fix-up replaces it by its neighbours either way; only the nested case differs from what a
// render would classify (a render that sees nested front faces over half its sphere calls
// the voxel exterior, and its fully covered cone would leak onto the surface).
std::vector<uint8_t> provenInsideVoxels(const TriangleMesh& object,
                                        const std::vector<glm::dvec3>& centres) {
  std::vector<uint8_t> inside(centres.size(), 0);
  const Box bounds = object.bounds();
  const glm::dvec3 origin = bounds.center();
  const WeldedMesh welded = weldPositions(object, origin);
  const WindingProbe probe(welded.positions, welded.indices,
                           closedComponentTriangles(welded.positions, welded.indices),
                           Box{bounds.min - origin, bounds.max - origin});
  if (probe.empty()) return inside;
  for (size_t i = 0; i < centres.size(); ++i)
    inside[i] = probe.side(centres[i] - origin) == WindingProbe::Side::Inside ? 1 : 0;
  return inside;
}

// Lattice coordinates at stride s along an axis of n voxels: multiples of s, and n - 1.
bool onLattice(int c, int s, int n) {
  return c % s == 0 || c == n - 1;
}

// Per point, a lower bound on its distance to the object's surface: the distance to the
// nearest of the bounding spheres of the triangles' Morton-ordered runs of 64 (0 inside one).
std::vector<double> surfaceDistanceLowerBounds(const TriangleMesh& object,
                                               const std::vector<glm::dvec3>& points) {
  const TriangleRuns runs =
      mortonTriangleRuns(object.positions, object.indices, object.bounds(), 64);
  std::vector<double> bound(points.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < points.size(); ++i)
    for (const TriangleRuns::Run& run : runs.runs)
      bound[i] =
          std::min(bound[i], std::max(0.0, glm::length(points[i] - run.centre) - run.radius));
  return bound;
}

// The coarse-to-fine schedule behind FieldBakeRequest::refineTolerance.  Every decision reads
// only values fixed at a coarser stride, so the result is the same at any thread count.
void refine(const glm::ivec3& res, double tolerance, std::vector<ConeSums>& sums,
            const std::vector<double>& surfaceDistance, double voxelEdge,
            const std::function<void(const std::vector<size_t>&)>& renderVoxels,
            const std::function<void(size_t)>& reportProgress) {
  auto index = [&](int x, int y, int z) {
    return (static_cast<size_t>(z) * res.y + y) * res.x + x;
  };
  constexpr int kCoarsest = 4;
  std::vector<size_t> ids;
  for (int z = 0; z < res.z; ++z)
    for (int y = 0; y < res.y; ++y)
      for (int x = 0; x < res.x; ++x)
        if (onLattice(x, kCoarsest, res.x) && onLattice(y, kCoarsest, res.y) &&
            onLattice(z, kCoarsest, res.z))
          ids.push_back(index(x, y, z));
  renderVoxels(ids);
  const double scale = 1.0 / (2.0 * std::numbers::pi);
  for (int s = kCoarsest / 2; s >= 1; s /= 2) {
    ids.clear();
    size_t interpolated = 0;
    for (int z = 0; z < res.z; ++z)
      for (int y = 0; y < res.y; ++y)
        for (int x = 0; x < res.x; ++x) {
          const glm::ivec3 p{x, y, z};
          bool coarse = true, here = true;
          glm::ivec3 lo, hi;
          glm::dvec3 t;
          for (int a = 0; a < 3; ++a) {
            here = here && onLattice(p[a], s, res[a]);
            coarse = coarse && onLattice(p[a], 2 * s, res[a]);
            if (onLattice(p[a], 2 * s, res[a])) {
              lo[a] = hi[a] = p[a];
              t[a] = 0.0;
            } else {
              lo[a] = p[a] / (2 * s) * (2 * s);
              hi[a] = std::min(lo[a] + 2 * s, res[a] - 1);
              t[a] = static_cast<double>(p[a] - lo[a]) / (hi[a] - lo[a]);
            }
          }
          if (!here || coarse) continue;  // not this stride's, or fixed already
          // The corners agree when each of the five sums spans at most `tolerance` (over 2 pi).
          ConeSums mixed;
          bool first = true;
          double lowV[5] = {}, highV[5] = {};
          for (int k = 0; k < 8; ++k) {
            const glm::ivec3 c{(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z};
            const ConeSums& v = sums[index(c.x, c.y, c.z)];
            const double w =
                ((k & 1) ? t.x : 1 - t.x) * ((k & 2) ? t.y : 1 - t.y) * ((k & 4) ? t.z : 1 - t.z);
            mixed.weightedDirection += w * v.weightedDirection;
            mixed.covered += w * v.covered;
            mixed.backFacing += w * v.backFacing;
            const double vals[5] = {v.weightedDirection.x, v.weightedDirection.y,
                                    v.weightedDirection.z, v.covered, v.backFacing};
            for (int i = 0; i < 5; ++i) {
              lowV[i] = first ? vals[i] : std::min(lowV[i], vals[i]);
              highV[i] = first ? vals[i] : std::max(highV[i], vals[i]);
            }
            first = false;
          }
          const size_t id = index(x, y, z);
          // Within a stride of the surface the sums can change between the corners however well
          // the corners agree (a feature smaller than the lattice, seen from far by every
          // corner and from near by the voxel): rendered there.
          bool agree = surfaceDistance[id] >= s * voxelEdge;
          for (int i = 0; i < 5; ++i) agree = agree && (highV[i] - lowV[i]) * scale <= tolerance;
          if (agree) {
            sums[id] = mixed;
            ++interpolated;
          } else {
            ids.push_back(id);
          }
        }
    renderVoxels(ids);
    reportProgress(interpolated);
  }
}

}  // namespace

FieldBakeResult bakeField(GlWorkerPool& pool, const FieldBakeRequest& req,
                          const std::function<void(size_t)>& progress,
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
  const std::vector<uint8_t> provenInside =
      req.cullInterior ? provenInsideVoxels(*req.object, centres) : std::vector<uint8_t>{};
  for (size_t i = 0; i < provenInside.size(); ++i)
    if (provenInside[i]) {
      sums[i] = insideClosedGeometry();
      ++result.provenInteriorVoxels;
    }

  // One renderer per worker for the whole bake (its mesh levels are built once), released on
  // its own thread with its context current.
  std::vector<std::unique_ptr<ConeRenderer>> renderers(static_cast<size_t>(pool.size()));
  std::vector<RasterStats> stats(renderers.size());
  struct Release {
    GlWorkerPool& pool;
    std::vector<std::unique_ptr<ConeRenderer>>& renderers;
    ~Release() {
      try {
        pool.run([&](gl::Context& ctx, int worker) {
          ctx.makeCurrent();
          renderers[static_cast<size_t>(worker)].reset();
        });
      } catch (...) {  // nothing to report from a destructor; the bake's own error wins
      }
    }
  } release{pool, renderers};
  std::mutex progressMutex;
  auto reportProgress = [&](size_t count) {
    if (!progress || count == 0) return;
    std::lock_guard lock(progressMutex);
    progress(count);
  };

  // Voxels go out in fixed chunks; a voxel's result depends only on its own centre, so the
  // output is the same whichever worker takes which chunk.
  auto renderVoxels = [&](const std::vector<size_t>& all) {
    std::vector<size_t> ids;
    for (size_t id : all)
      if (provenInside.empty() || !provenInside[id]) ids.push_back(id);
    constexpr size_t kChunk = 32;
    std::atomic<size_t> next{0};
    pool.run([&](gl::Context& ctx, int worker) {
      ctx.makeCurrent();
      std::unique_ptr<ConeRenderer>& renderer = renderers[static_cast<size_t>(worker)];
      if (!renderer) switch (req.method) {
          case Method::Naive:
            renderer = makeNaiveRenderer(ctx, *req.object, req.cube);
            break;
          case Method::Raster:
            renderer = makeRasterRenderer(ctx, *req.object, req.cube, req.lodErrorTexels,
                                          &stats[static_cast<size_t>(worker)],
                                          {.backFaces = req.cullBackFaces,
                                           .cones = req.cullCones,
                                           .sampleless = req.cullSampleless,
                                           .edges = req.cullEdges});
            break;
          case Method::Raycast:
            renderer = makeRaycastRenderer(*req.object, req.cube);
            break;
        }
      std::vector<glm::dvec3> batch;
      std::vector<ConeSums> batchSums;
      for (;;) {
        if (cancel && cancel->load()) throw Cancelled();
        const size_t begin = next.fetch_add(kChunk);
        if (begin >= ids.size()) break;
        const size_t count = std::min(kChunk, ids.size() - begin);
        batch.resize(count);
        batchSums.assign(count, ConeSums{});
        for (size_t k = 0; k < count; ++k) batch[k] = centres[ids[begin + k]];
        renderer->render(batch, batchSums);
        for (size_t k = 0; k < count; ++k) sums[ids[begin + k]] = batchSums[k];
        reportProgress(count);
      }
    });
    result.renderedVoxels += ids.size();
  };

  if (req.refineTolerance <= 0.0) {
    std::vector<size_t> all(f.voxelCount());
    std::iota(all.begin(), all.end(), size_t{0});
    renderVoxels(all);
  } else {
    const glm::dvec3 size = f.voxelSize();
    refine(f.res, req.refineTolerance, sums, surfaceDistanceLowerBounds(*req.object, centres),
           std::max({size.x, size.y, size.z}), renderVoxels, reportProgress);
  }

  for (const RasterStats& s : stats) {
    result.raster.trianglesSubmitted += s.trianglesSubmitted;
    result.raster.trianglesNaive += s.trianglesNaive;
    result.raster.voxelsCullingBackFaces += s.voxelsCullingBackFaces;
    result.raster.trianglesWithoutSamples += s.trianglesWithoutSamples;
    result.raster.clustersBackFacing += s.clustersBackFacing;
  }

  std::vector<uint8_t> interior(f.voxelCount());
  for (size_t i = 0; i < f.voxelCount(); ++i) {
    const Cone c = toCone(sums[i]);
    f.voxels[i] = glm::vec4(c.axis, c.A);
    interior[i] = (!provenInside.empty() && provenInside[i]) || isInterior(sums[i]) ? 1 : 0;
    result.interiorVoxels += interior[i];
  }
  fixInteriorVoxels(f, interior);
  applyBoundary(f);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace aof::bake
