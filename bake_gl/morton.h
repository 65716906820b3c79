// Morton (Z-order) codes: sorting by them keeps what is near in space near in memory.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "base/box.h"

namespace aof::bake {

constexpr uint32_t spreadBits(uint32_t v) {  // 10 bits -> every third bit
  v &= 1023u;
  v = (v | (v << 16)) & 0x030000FFu;
  v = (v | (v << 8)) & 0x0300F00Fu;
  v = (v | (v << 4)) & 0x030C30C3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

// The code of a point given in [0, 1]^3 (clamped), 10 bits per axis.
inline uint32_t mortonCode(const glm::dvec3& unit) {
  const glm::dvec3 u = glm::clamp(unit, 0.0, 1.0) * 1023.0;
  return spreadBits(static_cast<uint32_t>(u.x)) | (spreadBits(static_cast<uint32_t>(u.y)) << 1) |
         (spreadBits(static_cast<uint32_t>(u.z)) << 2);
}

// Triangles (those `keep` marks, or all when it is empty) in the Morton order of their
// centroids within `bounds`, cut into runs of `runLength` with a bounding sphere each (centred
// on the run's box): compact runs whose spheres make culling and distance bounds cheap.
struct TriangleRuns {
  struct Run {
    size_t first, end;  // into `order`
    glm::dvec3 centre;
    double radius;
  };
  std::vector<uint32_t> order;  // triangle indices
  std::vector<Run> runs;
};

inline TriangleRuns mortonTriangleRuns(const std::vector<glm::vec3>& p,
                                       const std::vector<uint32_t>& indices, const Box& bounds,
                                       size_t runLength, const std::vector<uint8_t>& keep = {}) {
  const glm::dvec3 extent = glm::max(bounds.size(), glm::dvec3(1e-30));
  auto corner = [&](uint32_t t, int k) { return glm::dvec3(p[indices[3 * size_t{t} + k]]); };
  std::vector<std::pair<uint32_t, uint32_t>> keyed;
  for (uint32_t t = 0; t < indices.size() / 3; ++t) {
    if (!keep.empty() && !keep[t]) continue;
    const glm::dvec3 centroid = (corner(t, 0) + corner(t, 1) + corner(t, 2)) / 3.0;
    keyed.push_back({mortonCode((centroid - bounds.min) / extent), t});
  }
  std::sort(keyed.begin(), keyed.end());
  TriangleRuns r;
  for (const auto& [key, t] : keyed) r.order.push_back(t);
  for (size_t first = 0; first < r.order.size(); first += runLength) {
    const size_t end = std::min(r.order.size(), first + runLength);
    Box box;
    for (size_t k = first; k < end; ++k)
      for (int c = 0; c < 3; ++c) box.extend(corner(r.order[k], c));
    TriangleRuns::Run run{first, end, box.center(), 0.0};
    for (size_t k = first; k < end; ++k)
      for (int c = 0; c < 3; ++c)
        run.radius = std::max(run.radius, glm::length(corner(r.order[k], c) - run.centre));
    r.runs.push_back(run);
  }
  return r;
}

}  // namespace aof::bake
