// Indexed triangles in one coordinate frame: the geometry every stage consumes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "base/box.h"

namespace aof {

struct TriangleMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // one per position, or empty
  std::vector<uint32_t> indices;   // three per triangle, counter-clockwise = front

  size_t triangleCount() const { return indices.size() / 3; }
  bool empty() const { return indices.empty(); }
  Box bounds() const;
  // Appends `other` transformed by `m` (normals by its inverse transpose); a transform with a
  // negative determinant (a mirror) reverses the winding so that front faces stay front.
  void append(const TriangleMesh& other, const glm::dmat4& m);
};

// SHA-256 of the positions and indices: what a baked field or decal records, and what the
// apply checks, so a directory baked from other geometry is refused.
std::string geometryHash(const TriangleMesh& m);

}  // namespace aof
