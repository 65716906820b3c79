// The field table in main memory, as the SPU jobs DMA it: two arrays over the fields that
// can touch the view, in the same order. Every job gets the whole cull array (it is small);
// after culling it gets the evaluation records of the fields that survive, with one DMA
// list. Records are plain little-endian structs laid out in quadwords, so the kernels load
// and splat them straight from the local store. Camera space is the camera's frame with
// its origin at the eye (glTF: -Z forward, +Y up).
#pragma once

#include <cstddef>
#include <cstdint>

namespace aof::spu {

// What a job needs to decide whether a field can touch its tile, and what fetching it costs.
struct alignas(16) FieldCullRecord {
  // The field box's corners in camera space, structure of arrays.
  float cornerX[8];
  float cornerY[8];
  float cornerZ[8];
  // Conservative screen rectangle of the box's projection in pixels: [x0, x1) x [y0, y1);
  // the whole image when the box reaches behind the eye.
  std::int32_t screenX0, screenY0, screenX1, screenY1;
  std::uint64_t textureEa = 0;
  std::uint32_t textureBytes = 0;  // slicePitch * res.z
  std::uint32_t field = 0;         // index in the engine's FieldSet (for labels)
};
static_assert(sizeof(FieldCullRecord) == 128);

// Everything the evaluation kernel needs, in the order the kernel loads it.
struct alignas(16) FieldEvalRecord {
  float objectFromCamera[3][4];  // rows (m_i0, m_i1, m_i2, t_i): q = M c + t
  float boxMin[4];               // object space; lane 3 unused
  float boxMax[4];
  float gridScale[4];  // 1 / voxel size: g = q * gridScale + gridBias
  float gridBias[4];   // -boxMin / voxel - 0.5 (voxel centres at integers)
  float gridMax[4];    // res - 1
  // The G-buffer's normals are in world space, so are these: rows of
  // diag(1 / voxel) * linear(objectFromWorld), and of linear(worldFromObject).
  float normalToVoxel[3][4];
  float axisToWorld[3][4];
  std::uint32_t res[3];
  std::uint32_t rowPitch;  // bytes, a multiple of 16
  std::uint32_t slicePitch;
  std::uint32_t selfFirst;  // receiver classes [selfFirst, selfLast] are this field's own object
  std::uint32_t selfLast;
  std::uint32_t textureBytes;
};
static_assert(sizeof(FieldEvalRecord) == 256);
static_assert(offsetof(FieldEvalRecord, res) == 224);

}  // namespace aof::spu
