#include "bake_gl/decal_fixup.h"

#include <algorithm>
#include <vector>

namespace aof::bake {
namespace {

bool onEdge(glm::ivec2 res, int x, int y) {
  return x == 0 || y == 0 || x == res.x - 1 || y == res.y - 1;
}

}  // namespace

size_t fillInteriorTexels(DecalLayers& d) {
  size_t filled = 0;
  for (int k = 0; k < kDecalLayers; ++k) {
    std::vector<uint8_t> known(d.interior.size());
    for (size_t i = 0; i < known.size(); ++i) known[i] = (d.interior[i] >> k) & 1 ? 0 : 1;
    for (bool changed = true; changed;) {
      changed = false;
      std::vector<uint8_t> next = known;
      for (int y = 0; y < d.res.y; ++y)
        for (int x = 0; x < d.res.x; ++x) {
          const size_t i = static_cast<size_t>(y) * d.res.x + x;
          if (known[i]) continue;
          double sum = 0.0;
          int count = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int nx = x + dx, ny = y + dy;
              if (nx < 0 || ny < 0 || nx >= d.res.x || ny >= d.res.y) continue;
              const size_t j = static_cast<size_t>(ny) * d.res.x + nx;
              if (known[j]) sum += d.occlusion[j][k], ++count;
            }
          if (count == 0) continue;
          d.occlusion[i][k] = static_cast<float>(sum / count);
          next[i] = 1;
          ++filled;
          changed = true;
        }
      known.swap(next);
    }
  }
  return filled;
}

void applyDecalBoundary(DecalImage& d) {
  float edgeMax = 0.0f;
  for (int y = 0; y < d.res.y; ++y)
    for (int x = 0; x < d.res.x; ++x)
      if (onEdge(d.res, x, y))
        for (int k = 0; k < kDecalLayers; ++k)
          edgeMax = std::max(edgeMax, d.layers[d.index(x, y)][k]);
  d.edgeMax = edgeMax;
  switch (d.boundary) {
    case Boundary::None:
      break;
    case Boundary::Fade:
      for (int y = 0; y < d.res.y; ++y)
        for (int x = 0; x < d.res.x; ++x)
          if (onEdge(d.res, x, y)) d.layers[d.index(x, y)] = glm::vec4(0.0f);
      break;
    case Boundary::Max:
      for (glm::vec4& t : d.layers)
        for (int k = 0; k < kDecalLayers; ++k) {
          const double remapped = edgeMax < 1.0f - 1e-6f ? (t[k] - edgeMax) / (1.0 - edgeMax) : 0.0;
          t[k] = static_cast<float>(std::clamp(remapped, 0.0, 1.0));
        }
      break;
  }
}

}  // namespace aof::bake
