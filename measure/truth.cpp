#include "measure/truth.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "base/error.h"
#include "measure/sampling.h"
#include "raytrace/ray_scene.h"

namespace aof::measure {

bool bakedOccludersUndeclared(const Scene& scene, const TruthOptions& options) {
  if (options.occluders != TruthOptions::Occluders::Baked || !options.objects.empty()) return false;
  return std::none_of(scene.nodes().begin(), scene.nodes().end(),
                      [](const Node& n) { return n.field || n.decal; });
}

void checkObjectsNamed(const Scene& scene, const TruthOptions& options) {
  for (const std::string& name : options.objects)
    if (scene.findNode(name) < 0)
      throw Error(scene.displayName() + ": --object: no node named '" + name + "'");
}

TriangleMesh occluderGeometry(const Scene& scene, const TruthOptions& options) {
  checkObjectsNamed(scene, options);
  std::vector<int> nodeOfTriangle;
  TriangleMesh world = scene.worldGeometry(&nodeOfTriangle);
  world.normals.clear();
  if (options.occluders == TruthOptions::Occluders::All || bakedOccludersUndeclared(scene, options))
    return world;

  const std::vector<Node>& nodes = scene.nodes();
  std::vector<char> named(nodes.size(), 0);
  for (const std::string& name : options.objects) named[scene.findNode(name)] = 1;
  auto isBaked = [&](int a) {
    return options.objects.empty() ? nodes[a].field || nodes[a].decal : named[a] != 0;
  };
  // i is part of a baked object: it lies in the subtree of a baked node and not in that of a
  // descendant object of the baked node's (Scene::isInObject), which is baked on its own.
  std::vector<char> baked(nodes.size(), 0);
  for (size_t i = 0; i < nodes.size(); ++i)
    for (int a = static_cast<int>(i); a >= 0 && !baked[i]; a = nodes[a].parent)
      baked[i] = isBaked(a) && scene.isInObject(static_cast<int>(i), a);
  // Unused vertices stay: the ray tracer only reads the vertices the indices name.
  std::vector<uint32_t> kept;
  for (size_t t = 0; t < world.triangleCount(); ++t)
    if (baked[nodeOfTriangle[t]])
      kept.insert(kept.end(), &world.indices[3 * t], &world.indices[3 * t + 3]);
  world.indices = std::move(kept);
  return world;
}

namespace {

struct PixelResult {
  float ao = 1.0f, valid = 0.0f, stdErr = 0.0f;
};

class Tracer {
 public:
  Tracer(const Scene& scene, const GBuffer& gbuffer, const TruthOptions& options)
      : gbuffer_(gbuffer),
        rays_(options.rays),
        seed_(options.seed),
        strata_(options.rays),
        occluders_(occluderGeometry(scene, options)),
        sceneDiagonal_(glm::length(scene.worldBounds().size())) {}

  PixelResult trace(int x, int y) const {
    const size_t i = gbuffer_.index(x, y);
    if (gbuffer_.isBackground(i)) return {};
    const glm::dvec3 normal(gbuffer_.normal[i]);
    const double length = glm::length(normal);
    if (!std::isfinite(length) || length == 0.0) return {};
    const glm::dvec3 p = gbuffer_.worldPoint(x, y);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return {};
    const Frame frame(normal / length);

    // Self-hit offset: the first term covers the scene's own tessellation and G-buffer
    // depth error, the second the float rounding of p itself (2^-24 |p| ~ 6e-8 |p|).
    const double eps = 1e-5 * sceneDiagonal_ + 1e-6 * glm::length(p);
    const glm::vec3 origin(p + frame.n * eps);
    const auto tnear = static_cast<float>(eps);
    constexpr float tfar = std::numeric_limits<float>::infinity();

    const uint64_t key = streamKey(seed_, i);
    int64_t hits = 0;
    for (int64_t s = 0; s < rays_; ++s) {
      const glm::dvec3 w = frame.toWorld(cosineHemisphere(strata_.sample(s, uniform2(key, s))));
      hits += occluders_.occluded(origin, glm::vec3(w), tnear, tfar);
    }
    const double occluded = static_cast<double>(hits) / static_cast<double>(rays_);
    return {
        static_cast<float>(1.0 - occluded), 1.0f,
        static_cast<float>(std::sqrt(occluded * (1.0 - occluded) / static_cast<double>(rays_)))};
  }

 private:
  const GBuffer& gbuffer_;
  int64_t rays_;
  uint64_t seed_;
  Strata strata_;
  raytrace::RayScene occluders_;
  double sceneDiagonal_;
};

void checkGBuffer(const GBuffer& g) {
  if (g.width() < 1 || g.height() < 1) throw Error("G-buffer: empty image");
  if (g.depth.size() != g.pixels() || g.normal.size() != g.pixels() ||
      g.objectId.size() != g.pixels())
    throw Error("G-buffer: channel sizes do not match its " + std::to_string(g.width()) + "x" +
                std::to_string(g.height()) + " image");
}

}  // namespace

AoImage computeTruth(const Scene& scene, const GBuffer& gbuffer, const TruthOptions& options) {
  if (options.rays < 1 || options.rays > 1'000'000)
    throw Error("truth: rays must be between 1 and 1000000, not " + std::to_string(options.rays));
  if (options.threads < 0) throw Error("truth: threads must be 0 (all cores) or more");
  checkGBuffer(gbuffer);

  const Tracer tracer(scene, gbuffer, options);
  AoImage image;
  image.width = gbuffer.width();
  image.height = gbuffer.height();
  image.ao.assign(gbuffer.pixels(), 1.0f);
  image.valid.assign(gbuffer.pixels(), 0.0f);
  image.stdErr.assign(gbuffer.pixels(), 0.0f);

  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, image.height);
  std::atomic<int> nextRow{0};
  auto work = [&] {
    for (int y = nextRow++; y < image.height; y = nextRow++)
      for (int x = 0; x < image.width; ++x) {
        const PixelResult r = tracer.trace(x, y);
        const size_t i = gbuffer.index(x, y);
        image.ao[i] = r.ao;
        image.valid[i] = r.valid;
        image.stdErr[i] = r.stdErr;
      }
  };
  {
    std::vector<std::jthread> workers;
    for (int t = 1; t < threads; ++t) workers.emplace_back(work);
    work();
  }
  return image;
}

}  // namespace aof::measure
