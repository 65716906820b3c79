#include "bake_gl/field_fixup.h"

#include <algorithm>
#include <cmath>

namespace aof::bake {
namespace {

bool onShell(const FieldVolume& f, int x, int y, int z) {
  return x == 0 || y == 0 || z == 0 || x == f.res.x - 1 || y == f.res.y - 1 || z == f.res.z - 1;
}

}  // namespace

size_t fixInteriorVoxels(FieldVolume& f, const std::vector<uint8_t>& interior) {
  std::vector<uint8_t> known(f.voxelCount());
  for (size_t i = 0; i < known.size(); ++i) known[i] = interior[i] ? 0 : 1;
  size_t fixed = 0;
  for (;;) {
    std::vector<std::pair<size_t, glm::vec4>> updates;
    for (int z = 0; z < f.res.z; ++z)
      for (int y = 0; y < f.res.y; ++y)
        for (int x = 0; x < f.res.x; ++x) {
          const size_t i = f.index(x, y, z);
          if (known[i]) continue;
          glm::dvec3 dir(0.0);
          double sumA = 0.0;
          int count = 0;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int nx = x + dx, ny = y + dy, nz = z + dz;
                if (nx < 0 || ny < 0 || nz < 0 || nx >= f.res.x || ny >= f.res.y || nz >= f.res.z)
                  continue;
                const size_t j = f.index(nx, ny, nz);
                if (!known[j]) continue;
                const glm::vec4& v = f.voxels[j];
                dir += static_cast<double>(v.w) * glm::dvec3(v);
                sumA += v.w;
                ++count;
              }
          if (count == 0) continue;
          const double len = glm::length(dir);
          const glm::vec3 axis = len > 1e-12 ? glm::vec3(dir / len) : glm::vec3(0.0f);
          updates.emplace_back(i, glm::vec4(axis, static_cast<float>(sumA / count)));
        }
    if (updates.empty()) break;
    for (const auto& [i, v] : updates) {
      f.voxels[i] = v;
      known[i] = 1;
    }
    fixed += updates.size();
  }
  return fixed;
}

void applyBoundary(FieldVolume& f) {
  float shellMax = 0.0f;
  for (int z = 0; z < f.res.z; ++z)
    for (int y = 0; y < f.res.y; ++y)
      for (int x = 0; x < f.res.x; ++x)
        if (onShell(f, x, y, z)) shellMax = std::max(shellMax, f.voxels[f.index(x, y, z)].w);
  f.shellMaxA = shellMax;
  switch (f.boundary) {
    case Boundary::None:
      break;
    case Boundary::Fade:
      for (int z = 0; z < f.res.z; ++z)
        for (int y = 0; y < f.res.y; ++y)
          for (int x = 0; x < f.res.x; ++x)
            if (onShell(f, x, y, z)) f.voxels[f.index(x, y, z)].w = 0.0f;
      break;
    case Boundary::Max: {
      const double m = shellMax;
      for (glm::vec4& v : f.voxels) {
        const double remapped = m < 1.0 - 1e-6 ? (v.w - m) / (1.0 - m) : 0.0;
        v.w = static_cast<float>(std::clamp(remapped, 0.0, 1.0));
      }
      break;
    }
  }
}

}  // namespace aof::bake
