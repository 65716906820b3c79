// The occlusion an object casts onto a receiver facing away from its decal plane, at each
// texel centre and layer height: o = (1/pi) * integral of V(w) cos(theta) over the
// hemisphere about the plane's normal (docs/decals.md).
#pragma once

#include <cstdint>
#include <vector>

#include "bake_gl/decal_heightfield.h"
#include "base/decal.h"
#include "base/triangle_mesh.h"

namespace aof::bake {

struct DecalLayers {
  glm::ivec2 res{0};
  std::vector<glm::vec4> occlusion;  // per texel (s fastest), per layer
  std::vector<uint8_t> interior;     // per texel, bit k: layer k's point lies inside the object
};

// Integration over the height field.  For an up-facing receiver the occluded set in one
// azimuth is a union of elevation intervals, one per column [bottom, top] the azimuth's
// line crosses; an interval [e0, e1] contributes (sin^2 e1 - sin^2 e0) / D of the
// cosine-weighted hemisphere when D azimuths are summed.  Exact for column-shaped objects
// up to the azimuth and height-map sampling.
DecalLayers integrateHeightField(const HeightField& h, const DecalFrame& worldFrame, glm::ivec2 res,
                                 int azimuths, int threads);

// The rays traceDecalRays casts per texel and layer for `raysPerPoint` asked: a side x side
// stratified pattern, side = round(sqrt(raysPerPoint)).
int stratifiedRayCount(int raysPerPoint);

// The same quantity from Embree rays against the object itself (stratified cosine-weighted
// directions, stratifiedRayCount of them): no column assumption, for measuring the
// integration's error.  The interior bits come from the height field, so both methods
// classify texels alike.
DecalLayers traceDecalRays(const TriangleMesh& world, const HeightField& h,
                           const DecalFrame& worldFrame, glm::ivec2 res, int raysPerPoint,
                           int threads);

}  // namespace aof::bake
