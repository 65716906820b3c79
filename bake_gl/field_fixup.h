// The two corrections a raw cubemap bake needs (NOTES.md, "incorrect self-occlusion" and
// "visible boundary").
#pragma once

#include <cstdint>
#include <vector>

#include "base/field.h"

namespace aof::bake {

// Interior voxels (inside closed geometry) read as fully occluded and would leak onto the
// object's own surface through trilinear filtering.  Each is replaced, layer by layer
// inward, by the mean of its already-known 26-neighbours: A averaged, axis the A-weighted
// mean direction.  Voxels no exterior voxel reaches (the whole box is inside) keep their
// bake.  Returns how many voxels were replaced.
size_t fixInteriorVoxels(FieldVolume& field, const std::vector<uint8_t>& interior);

// Records the shell's largest A, then brings the box faces to zero occlusion as
// field.boundary says.  With Max and a shell already at A = 1 nothing can be remapped and
// every A becomes 0 (the box is too tight for its object).
void applyBoundary(FieldVolume& field);

}  // namespace aof::bake
