// The first baker's path (--method naive): per voxel, six separate draws of the whole mesh
// into six N x N viewports, one read-back of every texel, the reduction on the CPU.
#pragma once

#include <memory>

#include "bake_gl/cone_renderer.h"
#include "base/triangle_mesh.h"
#include "gl/context.h"

namespace aof::bake {

std::unique_ptr<ConeRenderer> makeNaiveRenderer(gl::Context& ctx, const TriangleMesh& object,
                                                int cube);

}  // namespace aof::bake
