#include "measure/sphere_plane_gbuffer.h"

#include <cmath>
#include <limits>

namespace aof::measure {

double SpherePlane::groundOcclusion(const glm::dvec3& p) const {
  const double d = glm::length(centre - p);
  return radius * radius * (centre.y - p.y) / (d * d * d);
}

GBuffer sphereOverPlaneGBuffer(const Camera& camera, const SpherePlane& shapes) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  GBuffer g;
  g.camera = camera;
  g.depth.assign(g.pixels(), std::numeric_limits<float>::infinity());
  g.normal.assign(g.pixels(), glm::vec3(0.0f));
  g.objectId.assign(g.pixels(), kBackground);
  const glm::dvec3 eye = camera.eye();
  const glm::dmat3 rotation(camera.cameraToWorld);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      // The ray eye + t d with d = R cameraRay has view depth t, since cameraRay has z = -1.
      const glm::dvec3 d = rotation * camera.cameraRay(x, y);
      double tGround = kInf;
      if (d.y != 0.0) {
        const double t = -eye.y / d.y;
        const glm::dvec3 q = eye + t * d;
        if (t > 0 && std::abs(q.x) <= shapes.groundHalfSize &&
            std::abs(q.z) <= shapes.groundHalfSize)
          tGround = t;
      }
      double tSphere = kInf;
      const glm::dvec3 oc = eye - shapes.centre;
      const double a = glm::dot(d, d), b = glm::dot(d, oc),
                   c = glm::dot(oc, oc) - shapes.radius * shapes.radius;
      const double disc = b * b - a * c;
      if (disc >= 0) {
        const double t = (-b - std::sqrt(disc)) / a;
        if (t > 0) tSphere = t;
      }
      const size_t i = g.index(x, y);
      if (tSphere < tGround) {
        g.depth[i] = static_cast<float>(tSphere);
        g.normal[i] = glm::vec3(glm::normalize(eye + tSphere * d - shapes.centre));
        g.objectId[i] = shapes.sphereNode;
      } else if (tGround < kInf) {
        g.depth[i] = static_cast<float>(tGround);
        g.normal[i] = glm::vec3(0.0f, 1.0f, 0.0f);
        g.objectId[i] = shapes.groundNode;
      }
    }
  return g;
}

}  // namespace aof::measure
