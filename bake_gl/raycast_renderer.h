// The ray-traced bake (--method raycast): the same estimator as the cubemap bake (one ray
// through each texel centre of an N x N cubemap, weighted by the texel's exact solid angle)
// traced with Embree instead of rasterised, for the side-by-side comparison.
#pragma once

#include <memory>

#include "bake_gl/cone_renderer.h"
#include "base/triangle_mesh.h"

namespace aof::bake {

std::unique_ptr<ConeRenderer> makeRaycastRenderer(const TriangleMesh& object, int cube);

}  // namespace aof::bake
