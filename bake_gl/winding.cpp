#include "bake_gl/winding.h"

#include <algorithm>
#include <array>
#include <numeric>
#include <utility>

#include <meshoptimizer.h>

#include "bake_gl/morton.h"

namespace aof::bake {
namespace {

constexpr size_t kChunkTriangles = 64;

uint64_t edgeKey(uint32_t from, uint32_t to) {
  return static_cast<uint64_t>(from) << 32 | to;
}

}  // namespace

std::vector<uint8_t> closedComponentTriangles(const std::vector<glm::vec3>& p,
                                              const std::vector<uint32_t>& indices) {
  const size_t triangles = indices.size() / 3;
  auto degenerate = [&](size_t t) {
    const uint32_t a = indices[3 * t], b = indices[3 * t + 1], c = indices[3 * t + 2];
    return a == b || b == c || c == a;
  };
  std::vector<std::pair<uint64_t, uint32_t>> edges;  // directed edge -> triangle
  for (size_t t = 0; t < triangles; ++t) {
    if (degenerate(t)) continue;
    for (int k = 0; k < 3; ++k)
      edges.push_back(
          {edgeKey(indices[3 * t + k], indices[3 * t + (k + 1) % 3]), static_cast<uint32_t>(t)});
  }
  std::sort(edges.begin(), edges.end());
  std::vector<uint32_t> parent(triangles);
  std::iota(parent.begin(), parent.end(), 0u);
  auto root = [&](uint32_t t) {
    while (parent[t] != t) t = parent[t] = parent[parent[t]];
    return t;
  };
  std::vector<uint8_t> open(triangles, 0);
  auto count = [&](uint64_t key) {
    const auto range =
        std::equal_range(edges.begin(), edges.end(), std::pair{key, 0u},
                         [](const auto& x, const auto& y) { return x.first < y.first; });
    return std::pair{static_cast<size_t>(range.second - range.first), range.first};
  };
  for (const auto& [key, t] : edges) {
    const auto [same, sameAt] = count(key);
    const auto [reverse, reverseAt] = count(key << 32 | key >> 32);
    if (same != 1 || reverse != 1) {
      open[t] = 1;
      continue;
    }
    const uint32_t a = root(t), b = root(reverseAt->second);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<double> volume(triangles, 0.0);
  std::vector<uint8_t> componentOpen(triangles, 0);
  for (size_t t = 0; t < triangles; ++t) {
    if (degenerate(t)) continue;
    const uint32_t r = root(static_cast<uint32_t>(t));
    componentOpen[r] |= open[t];
    const glm::dvec3 a(p[indices[3 * t]]), b(p[indices[3 * t + 1]]), c(p[indices[3 * t + 2]]);
    volume[r] += glm::dot(a, glm::cross(b, c));
  }
  std::vector<uint8_t> closed(triangles, 0);
  for (size_t t = 0; t < triangles; ++t) {
    if (degenerate(t)) continue;
    const uint32_t r = root(static_cast<uint32_t>(t));
    closed[t] = !componentOpen[r] && volume[r] > 0.0 ? 1 : 0;
  }
  return closed;
}

WeldedMesh weldPositions(const TriangleMesh& mesh, const glm::dvec3& origin) {
  std::vector<glm::vec3> local(mesh.positions.size());
  for (size_t i = 0; i < local.size(); ++i)
    local[i] = glm::vec3(glm::dvec3(mesh.positions[i]) - origin);
  std::vector<uint32_t> remap(local.size());
  const size_t unique = local.empty() ? 0
                                      : meshopt_generateVertexRemap(
                                            remap.data(), mesh.indices.data(), mesh.indices.size(),
                                            local.data(), local.size(), sizeof(glm::vec3));
  WeldedMesh w;
  w.positions.resize(unique);
  if (unique)
    meshopt_remapVertexBuffer(w.positions.data(), local.data(), local.size(), sizeof(glm::vec3),
                              remap.data());
  w.indices.resize(mesh.indices.size());
  for (size_t k = 0; k < w.indices.size(); ++k) w.indices[k] = remap[mesh.indices[k]];
  return w;
}

WindingProbe::WindingProbe(const std::vector<glm::vec3>& p, const std::vector<uint32_t>& indices,
                           const std::vector<uint8_t>& closed, const Box& b) {
  const TriangleRuns runs = mortonTriangleRuns(p, indices, b, kChunkTriangles, closed);
  for (uint32_t t : runs.order)
    for (int k = 0; k < 3; ++k) corners_.push_back(glm::dvec3(p[indices[3 * t + k]]));
  for (const TriangleRuns::Run& run : runs.runs)
    chunks_.push_back({static_cast<uint32_t>(3 * run.first), static_cast<uint32_t>(3 * run.end),
                       run.centre, run.radius});
  scale_ = glm::length(b.size());
}

WindingProbe::Side WindingProbe::side(const glm::dvec3& eye) const {
  static constexpr std::array<glm::dvec3, 3> kDirections{
      glm::dvec3(0.5257311121, 0.6881909602, 0.5), glm::dvec3(-0.3090169944, 0.5, -0.8090169944),
      glm::dvec3(0.8506508084, -0.4253254042, 0.3090169944)};
  for (const glm::dvec3& d0 : kDirections) {
    const glm::dvec3 d = glm::normalize(d0);
    int winding = 0;
    if (cross(eye, d, winding)) return winding == 0 ? Side::Outside : Side::Inside;
  }
  return Side::Unknown;
}

bool WindingProbe::cross(const glm::dvec3& eye, const glm::dvec3& d, int& winding) const {
  constexpr double kEdge = 1e-7;
  const double nearT = 1e-9 * scale_;
  for (const Chunk& c : chunks_) {
    const glm::dvec3 m = c.centre - eye;
    const double along = glm::dot(m, d);
    if (along < -c.radius || glm::dot(m, m) - along * along > c.radius * c.radius) continue;
    for (uint32_t k = c.first; k < c.end; k += 3) {
      const glm::dvec3 &a = corners_[k], e1 = corners_[k + 1] - a, e2 = corners_[k + 2] - a;
      const glm::dvec3 q = glm::cross(d, e2);
      const double det = glm::dot(e1, q);
      if (det == 0.0) continue;  // parallel: the neighbours' edges decide
      const glm::dvec3 s = eye - a;
      const double u = glm::dot(s, q) / det;
      const glm::dvec3 r = glm::cross(s, e1);
      const double v = glm::dot(d, r) / det, t = glm::dot(e2, r) / det;
      if (u < -kEdge || v < -kEdge || u + v > 1.0 + kEdge || t < -nearT) continue;
      if (u < kEdge || v < kEdge || u + v > 1.0 - kEdge || t < nearT) return false;
      winding += det < 0.0 ? 1 : -1;  // det < 0: the ray leaves through a back face
    }
  }
  return true;
}

}  // namespace aof::bake
