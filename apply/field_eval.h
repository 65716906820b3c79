// The reference statement of applying one field at one receiver (docs/apply.md): the math
// the GL shader and the SPU kernel implement, written plainly in double precision.
#pragma once

#include "apply/apply_settings.h"
#include "apply/field_set.h"

namespace aof::apply {

// A sampled axis no longer than this has no direction (the cone is taken to lie on the horizon).
// The bound is the RGBA8 quantisation: a zero axis is stored as bytes 127 or 128 per channel
// (0.5 * 255 = 127.5 rounds to one of them) and decodes to a length of up to sqrt(3) / 255 =
// 0.0068, as does any trilinear blend of such texels, while a stored unit axis decodes to
// about 0.99 or more.  Above the first and far below the second; a power of two, so that its
// square is exact in float for the GL shader and the SPU kernel.
constexpr double kShortestAxis = 1.0 / 64.0;

struct ConeSample {
  glm::dvec3 axis{0.0};  // object space, not normalised (its length shrinks where axes spread)
  double A = 0.0;
};

// Trilinear sample at continuous voxel coordinates g (voxel centres at integers), clamped to
// the grid; RGBA8 texels decode as byte / 255, axis = rgb * 2 - 1.
ConeSample sampleField(const FieldInstance& f, const glm::dvec3& g);

// Occlusion o in [0, 1] that field f casts at world point p with unit world normal n, or 0
// when p lies outside the field's box.  `self`: the pixel belongs to the field's own object.
double fieldOcclusion(const FieldInstance& f, const glm::dvec3& p, const glm::dvec3& n, bool self,
                      const ApplySettings& s);

}  // namespace aof::apply
