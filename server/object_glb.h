// One object's geometry as a self-contained GLB: a single node at the origin holding the
// object-space triangles exactly as the planner sees them (positions and indices as stored,
// normals so the loader keeps the indexing), so that the server computes the same bake key.
#pragma once

#include <string>

#include "bake_gl/bake_scene.h"

namespace aof::server {

std::string objectGlb(const bake::ObjectPlan& plan);

}  // namespace aof::server
