// Bakes one decal: the height field through GL, the layers' occlusion from the chosen
// method, then the interior fill and the boundary treatment.
#pragma once

#include <optional>
#include <string_view>

#include "bake_gl/decal_plan.h"
#include "base/decal.h"
#include "gl/context.h"

namespace aof::bake {

enum class DecalMethod {
  HeightField,  // integration over the rendered height field (the default; docs/decals.md)
  Raycast,      // Embree rays against the object at every texel and layer
};
std::string_view toString(DecalMethod m);
std::optional<DecalMethod> parseDecalMethod(std::string_view s);

struct DecalBakeRequest {
  const DecalPlan* plan = nullptr;
  DecalMethod method = DecalMethod::HeightField;
  Boundary boundary = Boundary::Fade;
  bool fillInterior = true;  // false keeps the raw interior (for measuring the halo it causes)
  int azimuths = 64;         // height-field integration
  int rays = 256;            // raycast, per texel and layer
  int oversample = 4;        // height-map texels per decal texel and axis
  int threads = 1;           // CPU threads for the integration (results do not depend on it)
};

struct DecalBakeResult {
  DecalImage image;
  glm::ivec2 heightFieldRes{0};
  size_t interiorTexels = 0;  // texel-layers inside the object
  double seconds = 0.0;
};

// `ctx` must be current on the calling thread.
DecalBakeResult bakeDecal(gl::Context& ctx, const DecalBakeRequest& request);

}  // namespace aof::bake
