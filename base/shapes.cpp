#include "base/shapes.h"

#include <cmath>
#include <numbers>

namespace aof::shapes {

TriangleMesh uvSphere(const glm::dvec3& c, double r, int segments, int rings) {
  TriangleMesh m;
  for (int j = 0; j <= rings; ++j) {
    const double theta = std::numbers::pi * j / rings;
    for (int i = 0; i <= segments; ++i) {
      const double phi = 2 * std::numbers::pi * i / segments;
      const glm::dvec3 n(std::sin(theta) * std::cos(phi), std::cos(theta),
                         std::sin(theta) * std::sin(phi));
      m.positions.push_back(glm::vec3(c + r * n));
      m.normals.push_back(glm::vec3(n));
    }
  }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const uint32_t a = j * (segments + 1) + i, b = a + segments + 1;
      m.indices.insert(m.indices.end(), {a, a + 1, b, a + 1, b + 1, b});
    }
  return m;
}

TriangleMesh box(const glm::dvec3& lo, const glm::dvec3& hi) {
  TriangleMesh m;
  const glm::dvec3 centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      glm::dvec3 n(0.0);
      n[axis] = sign;
      glm::dvec3 u(0.0), v(0.0);
      u[(axis + 1) % 3] = 1;
      v[(axis + 2) % 3] = 1;
      if (sign < 0) std::swap(u, v);  // keep u x v = n
      const uint32_t base = static_cast<uint32_t>(m.positions.size());
      for (auto [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        m.positions.push_back(glm::vec3(
            centre + half * (n + static_cast<double>(a) * u + static_cast<double>(b) * v)));
        m.normals.push_back(glm::vec3(n));
      }
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
  return m;
}

TriangleMesh quadY(double y, double h) {
  TriangleMesh m;
  m.positions = {{-h, y, -h}, {h, y, -h}, {h, y, h}, {-h, y, h}};
  m.normals.assign(4, glm::vec3(0, 1, 0));
  m.indices = {0, 2, 1, 0, 3, 2};
  return m;
}

}  // namespace aof::shapes
