// The reference statement of applying one decal at one receiver (docs/decals.md): what the
// GL shader and the SPU kernel implement, in double precision.
#pragma once

#include <glm/glm.hpp>

#include "apply/apply_settings.h"
#include "apply/field_set.h"

namespace aof::apply {

// Bilinear sample of the four layers at continuous texel coordinates g (texel centres at
// integers), clamped to the texture; RGBA8 texels decode as byte / 255.
glm::dvec4 sampleDecal(const DecalInstance& d, const glm::dvec2& g);

// The occlusion of the layers at height w (decal units): linear between the layers at
// w = 0, 1/4, 1/2, 3/4 and 0 at w = 1; below the plane the plane layer fades to 0 over
// kDecalBelow; outside [-kDecalBelow, 1] nothing.
double layerOcclusion(const glm::dvec4& layers, double w);

// Occlusion in [0, 1] that decal d casts at world point p with unit world normal n, or 0
// outside its region.  The layers hold the occlusion for a receiver facing along the plane's
// normal N; another receiver gets it scaled by (1 + n.N) / 2 (docs/decals.md).  `self`:
// the pixel lies on the decal's own object, which receives nothing unless
// settings.decalOnSelf.
double decalOcclusion(const DecalInstance& d, const glm::dvec3& p, const glm::dvec3& n, bool self,
                      const ApplySettings& settings);

}  // namespace aof::apply
