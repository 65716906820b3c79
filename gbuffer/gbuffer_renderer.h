// `aofield gbuffer`: rasterises the whole scene with a GL backend into a G-buffer (view
// depth, world normal, node index) as a deferred renderer would.
#pragma once

#include "base/camera.h"
#include "base/gbuffer.h"
#include "base/scene.h"
#include "gl/context.h"

namespace aof {

GBuffer renderGBuffer(gl::Context& ctx, const Scene& scene, const Camera& camera);

}  // namespace aof
