// Exact occlusion references for the tests: the cosine-weighted fraction of a receiver's
// hemisphere that a polygon, or a convex mesh, covers.
#pragma once

#include <span>

#include <glm/glm.hpp>

#include "base/triangle_mesh.h"

namespace aof::measure {

// Lambert's formula for the point-to-polygon form factor: with r_i the polygon's vertices
// relative to p, clipped to the hemisphere n . r >= 0,
//   o = (1 / 2 pi) | sum_i angle(r_i, r_i+1) n . normalize(r_i x r_i+1) |
// (Lambert 1760; in this form e.g. Baum, Rushmeier & Winget 1989, "Improving radiosity
// solutions through the use of analytically determined form-factors").  `n` is unit; the polygon is
// planar and simple.
double polygonOcclusion(const glm::dvec3& p, const glm::dvec3& n,
                        std::span<const glm::dvec3> polygon);

// The occlusion a closed convex mesh casts on a receiver outside it: the sum over the
// triangles facing p, which tile the mesh's silhouette exactly once.
double convexMeshOcclusion(const glm::dvec3& p, const glm::dvec3& n, const TriangleMesh& mesh);

}  // namespace aof::measure
