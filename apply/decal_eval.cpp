#include "apply/decal_eval.h"

#include <algorithm>
#include <cmath>

namespace aof::apply {
namespace {

glm::dvec4 texel(const DecalInstance& d, int x, int y) {
  const size_t i = static_cast<size_t>(y) * d.res.x + x;
  if (d.format == FieldFormat::Float) return glm::dvec4(d.layers[i]);
  glm::dvec4 v;
  for (int k = 0; k < kDecalLayers; ++k) v[k] = d.texels[i][kDecalLayerChannel[k]] / 255.0;
  return v;
}

}  // namespace

glm::dvec4 sampleDecal(const DecalInstance& d, const glm::dvec2& gIn) {
  int i0[2], i1[2];
  double t[2];
  for (int c = 0; c < 2; ++c) {
    const double g = std::clamp(gIn[c], 0.0, static_cast<double>(d.res[c] - 1));
    i0[c] = std::min(static_cast<int>(std::floor(g)), d.res[c] - 1);
    i1[c] = std::min(i0[c] + 1, d.res[c] - 1);
    t[c] = g - i0[c];
  }
  return (1 - t[0]) * (1 - t[1]) * texel(d, i0[0], i0[1]) +
         t[0] * (1 - t[1]) * texel(d, i1[0], i0[1]) + (1 - t[0]) * t[1] * texel(d, i0[0], i1[1]) +
         t[0] * t[1] * texel(d, i1[0], i1[1]);
}

double layerOcclusion(const glm::dvec4& layers, double w) {
  if (!(w >= -kDecalBelow && w <= 1.0)) return 0.0;
  if (w < 0.0) return layers[0] * (1.0 + w / kDecalBelow);
  const double x = w * kDecalLayers;  // layer k at x = k, zero at x = 4
  const int k = std::min(static_cast<int>(x), kDecalLayers - 1);
  const double f = x - k;
  const double above = k + 1 < kDecalLayers ? layers[k + 1] : 0.0;
  return layers[k] * (1.0 - f) + above * f;
}

double decalOcclusion(const DecalInstance& d, const glm::dvec3& p, const glm::dvec3& n, bool self,
                      const ApplySettings& s) {
  if (self && !s.decalOnSelf) return 0.0;
  const glm::dvec3 q = glm::dvec3(d.decalFromWorld * glm::dvec4(p, 1.0));
  if (!(q.x >= 0.0 && q.x <= 1.0 && q.y >= 0.0 && q.y <= 1.0)) return 0.0;
  const double o =
      layerOcclusion(sampleDecal(d, glm::dvec2(q.x * d.res.x - 0.5, q.y * d.res.y - 0.5)), q.z);
  const double facing = 0.5 * (1.0 + std::clamp(glm::dot(n, d.planeNormal), -1.0, 1.0));
  return std::clamp(o * facing, 0.0, 1.0);
}

}  // namespace aof::apply
