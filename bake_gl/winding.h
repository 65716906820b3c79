// Inside or outside closed geometry: the winding number of a mesh's closed, outward-facing
// components at a point, counted along rays.  The raster bake culls back faces where it is 0
// (raster_renderer.h), and the field bake does not render voxels where it is positive
// (field_baker.h).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "base/box.h"
#include "base/triangle_mesh.h"

namespace aof::bake {

// A mesh welded on position alone, relative to `origin` (glTF splits vertices at normal and UV
// seams, which would leave every seam an open edge).
struct WeldedMesh {
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices;
};
WeldedMesh weldPositions(const TriangleMesh& mesh, const glm::dvec3& origin);

// Per triangle: 1 where it belongs to a closed, consistently wound, outward-facing component
// (edge-connected; every directed edge met once, and its reverse once; positive volume).  A
// ray from a point outside every such component enters each component before it can leave
// it, so none of their back faces is ever the nearest surface there.  Degenerate triangles
// (a repeated index) cover nothing and are left out of the analysis.
std::vector<uint8_t> closedComponentTriangles(const std::vector<glm::vec3>& positions,
                                              const std::vector<uint32_t>& indices);

// The closed components' triangles (each once) in chunks with bounding spheres, for the
// winding number at a point: counted along a ray, exits minus entries.
class WindingProbe {
 public:
  // `closed` as closedComponentTriangles gives it; `bounds` holds the positions.
  WindingProbe(const std::vector<glm::vec3>& positions, const std::vector<uint32_t>& indices,
               const std::vector<uint8_t>& closed, const Box& bounds);

  bool empty() const { return chunks_.empty(); }

  enum class Side { Outside, Inside, Unknown };

  // Outside: `eye` is certainly outside every closed component (winding number 0 along a ray
  // that passes no edge, vertex or surface within a tolerance); Inside: certainly inside one
  // (the winding number counts the components holding the eye, each outward-facing); Unknown
  // when three rays could not tell.
  Side side(const glm::dvec3& eye) const;

 private:
  struct Chunk {
    uint32_t first, end;
    glm::dvec3 centre;
    double radius;
  };

  // Adds exits minus entries along the ray to `winding`; false when some crossing lies too
  // close to an edge or to the ray's origin to be counted for sure.
  bool cross(const glm::dvec3& eye, const glm::dvec3& d, int& winding) const;

  std::vector<glm::dvec3> corners_;
  std::vector<Chunk> chunks_;
  double scale_ = 0.0;
};

}  // namespace aof::bake
