#include "bake_gl/raycast_renderer.h"

#include "bake_gl/cone.h"
#include "bake_gl/cubemap.h"
#include "bake_gl/depth_range.h"
#include "raytrace/ray_scene.h"

namespace aof::bake {
namespace {

class RaycastRenderer final : public ConeRenderer {
 public:
  RaycastRenderer(const TriangleMesh& object, int cube)
      : n_(cube),
        table_(cube),
        bounds_(object.bounds()),
        origin_(bounds_.center()),
        scene_(relative(object, origin_)) {
    localBounds_ = {bounds_.min - origin_, bounds_.max - origin_};
  }

  void render(std::span<const glm::dvec3> centres, std::span<ConeSums> out) override {
    for (size_t v = 0; v < centres.size(); ++v) {
      const glm::dvec3 eye = centres[v] - origin_;
      const DepthRange range = depthRangeFor(localBounds_, eye);
      ConeSums s;
      for (int f = 0; f < 6; ++f)
        for (int j = 0; j < n_; ++j)
          for (int i = 0; i < n_; ++i) {
            const glm::dvec3& d = table_.direction(f, i, j);
            const raytrace::RayScene::Hit hit = scene_.nearest(
                glm::vec3(eye), glm::vec3(d), static_cast<float>(range.nearPlane),
                static_cast<float>(range.farPlane * 1.8), static_cast<float>(kCoincidentFaces));
            if (hit == raytrace::RayScene::Hit::None) continue;
            const double w = table_.solidAngle(i, j);
            s.weightedDirection += w * d;
            s.covered += w;
            if (hit == raytrace::RayScene::Hit::BackFace) s.backFacing += w;
          }
      out[v] = s;
    }
  }

 private:
  static TriangleMesh relative(const TriangleMesh& m, const glm::dvec3& origin) {
    TriangleMesh r;
    r.indices = m.indices;
    r.positions.reserve(m.positions.size());
    for (const glm::vec3& p : m.positions) r.positions.push_back(glm::vec3(glm::dvec3(p) - origin));
    return r;
  }

  int n_;
  CubemapTable table_;
  Box bounds_, localBounds_;
  glm::dvec3 origin_;
  raytrace::RayScene scene_;
};

}  // namespace

std::unique_ptr<ConeRenderer> makeRaycastRenderer(const TriangleMesh& object, int cube) {
  return std::make_unique<RaycastRenderer>(object, cube);
}

}  // namespace aof::bake
