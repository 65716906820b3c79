// The decal's two corrections, as for fields (field_fixup.h): texels whose layer point lies
// inside the object, and the rectangle's edges.
#pragma once

#include <cstddef>

#include "bake_gl/decal_occlusion.h"
#include "base/decal.h"

namespace aof::bake {

// A layer point inside the object reads fully occluded; bilinear filtering would spread
// that onto the ground around the object's outline as a dark halo (the talk's "halos
// around height changes").  Each such texel is replaced, ring by ring inward, by the mean
// of its already-known 8-neighbours in the same layer.  Returns the texel-layers replaced.
size_t fillInteriorTexels(DecalLayers& layers);

// Records the outer ring's largest occlusion in d.edgeMax, then brings the rectangle's
// edges to zero as d.boundary says (fade: the outer ring is zero; max: the talk's remap).
void applyDecalBoundary(DecalImage& d);

}  // namespace aof::bake
