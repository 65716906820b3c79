#include "measure/polygon_occlusion.h"

#include <cmath>
#include <numbers>
#include <vector>

namespace aof::measure {

double polygonOcclusion(const glm::dvec3& p, const glm::dvec3& n,
                        std::span<const glm::dvec3> polygon) {
  // Sutherland-Hodgman against the tangent plane.
  std::vector<glm::dvec3> r;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const glm::dvec3 a = polygon[i] - p, b = polygon[(i + 1) % polygon.size()] - p;
    const double da = glm::dot(n, a), db = glm::dot(n, b);
    if (da >= 0) r.push_back(a);
    if ((da >= 0) != (db >= 0)) r.push_back(a + (b - a) * (da / (da - db)));
  }
  double sum = 0.0;
  for (size_t i = 0; i < r.size(); ++i) {
    const glm::dvec3 a = r[i], b = r[(i + 1) % r.size()];
    const glm::dvec3 c = glm::cross(a, b);
    const double s = glm::length(c);
    if (s == 0.0) continue;
    sum += std::atan2(s, glm::dot(a, b)) * glm::dot(n, c) / s;
  }
  return std::abs(sum) / (2.0 * std::numbers::pi);
}

double convexMeshOcclusion(const glm::dvec3& p, const glm::dvec3& n, const TriangleMesh& mesh) {
  double o = 0.0;
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const glm::dvec3 v[3] = {glm::dvec3(mesh.positions[mesh.indices[3 * t]]),
                             glm::dvec3(mesh.positions[mesh.indices[3 * t + 1]]),
                             glm::dvec3(mesh.positions[mesh.indices[3 * t + 2]])};
    if (glm::dot(glm::cross(v[1] - v[0], v[2] - v[0]), p - v[0]) > 0)
      o += polygonOcclusion(p, n, v);
  }
  return o;
}

}  // namespace aof::measure
