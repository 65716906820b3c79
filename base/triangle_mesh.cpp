#include "base/triangle_mesh.h"

#include <span>

#include "base/hash.h"

namespace aof {

Box TriangleMesh::bounds() const {
  Box b;
  for (uint32_t i : indices) b.extend(glm::dvec3(positions[i]));
  return b;
}

void TriangleMesh::append(const TriangleMesh& other, const glm::dmat4& m) {
  const uint32_t base = static_cast<uint32_t>(positions.size());
  const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(glm::dmat3(m)));
  const bool keepNormals =
      (normals.size() == positions.size()) && (other.normals.size() == other.positions.size());
  if (!keepNormals) normals.clear();
  for (const glm::vec3& p : other.positions) positions.push_back(glm::vec3(m * glm::dvec4(p, 1.0)));
  if (keepNormals) {
    for (const glm::vec3& n : other.normals) {
      glm::dvec3 t = normalMatrix * glm::dvec3(n);
      double len = glm::length(t);
      normals.push_back(len > 0 ? glm::vec3(t / len) : glm::vec3(0));
    }
  }
  const bool mirror = glm::determinant(glm::dmat3(m)) < 0;
  for (size_t t = 0; t + 2 < other.indices.size(); t += 3) {
    uint32_t a = other.indices[t], b = other.indices[t + 1], c = other.indices[t + 2];
    if (mirror) std::swap(b, c);
    indices.insert(indices.end(), {base + a, base + b, base + c});
  }
}

std::string geometryHash(const TriangleMesh& m) {
  Sha256 h;
  h.update(std::as_bytes(std::span(m.positions)));
  h.update(std::as_bytes(std::span(m.indices)));
  return h.hex();
}

}  // namespace aof
