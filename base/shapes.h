// Closed-form test shapes as triangle meshes (counter-clockwise seen from outside).
#pragma once

#include "base/triangle_mesh.h"

namespace aof::shapes {

TriangleMesh uvSphere(const glm::dvec3& centre, double radius, int segments = 96, int rings = 48);
TriangleMesh box(const glm::dvec3& min, const glm::dvec3& max);
TriangleMesh quadY(double y, double halfSize);  // facing +y

}  // namespace aof::shapes
