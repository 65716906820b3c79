#include "bake_gl/cubemap.h"

#include <cmath>

namespace aof::bake {

const std::array<CubeFace, 6>& cubeFaces() {
  // forward, right = forward x up, up.
  static const std::array<CubeFace, 6> faces = [] {
    const glm::dvec3 px(1, 0, 0), py(0, 1, 0), pz(0, 0, 1);
    std::array<std::pair<glm::dvec3, glm::dvec3>, 6> fu = {
        {{px, py}, {-px, py}, {py, -pz}, {-py, pz}, {pz, py}, {-pz, py}}};
    std::array<CubeFace, 6> out;
    for (int f = 0; f < 6; ++f)
      out[f] = {fu[f].first, glm::cross(fu[f].first, fu[f].second), fu[f].second};
    return out;
  }();
  return faces;
}

double faceRegionSolidAngle(double x0, double y0, double x1, double y1) {
  auto F = [](double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1.0)); };
  return F(x1, y1) - F(x0, y1) - F(x1, y0) + F(x0, y0);
}

CubemapTable::CubemapTable(int n) : n_(n) {
  solidAngle_.resize(static_cast<size_t>(n) * n);
  directions_.resize(static_cast<size_t>(6) * n * n);
  const double step = 2.0 / n;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x0 = -1 + i * step, y0 = -1 + j * step;
      solidAngle_[static_cast<size_t>(j) * n + i] =
          faceRegionSolidAngle(x0, y0, x0 + step, y0 + step);
    }
  for (int f = 0; f < 6; ++f) {
    const CubeFace& face = cubeFaces()[f];
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double u = -1 + (i + 0.5) * step, v = -1 + (j + 0.5) * step;
        directions_[(static_cast<size_t>(f) * n + j) * n + i] =
            glm::normalize(face.forward + u * face.right + v * face.up);
      }
  }
}

}  // namespace aof::bake
