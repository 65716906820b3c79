// The decal table in main memory (docs/spu-engine.md, "Decals"): for every AO decal that
// can touch the view, a cull record (the same FieldCullRecord as the fields': the corners of
// the decal's region in camera space and its screen rectangle) and an evaluation record,
// plus the decal's DXT5 blocks as stored in the .aodecal file. The PPU bins the decals'
// rectangles to tiles when it builds the job list; a job whose tile no decal reaches does
// no decal DMA.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "spu_sim/field_table.h"
#include "spu_sim/main_memory.h"

namespace aof::spu {

struct alignas(16) DecalEvalRecord {
  float decalFromCamera[3][4];  // rows: (s, t, w) = M c + t, c in camera space
  float planeNormal[4];         // world space (as the G-buffer's normals), unit; lane 3 unused
  float texelScale[4];          // res.x, res.y (texel coordinate g = s * res - 0.5)
  float texelMax[4];            // res.x - 1, res.y - 1
  std::uint32_t res[2];
  std::uint32_t blocksX, blocksY;
  std::uint32_t blockPitch;           // bytes per row of blocks: blocksX * 16
  std::uint32_t selfFirst, selfLast;  // receiver classes of the decal's own object
  std::uint32_t blockBytes;           // blocksX * blocksY * 16
  std::uint64_t blocksEa = 0;
  std::uint32_t decal = 0;  // index in the engine's FieldSet decals (labels)
  std::uint32_t pad = 0;
};
static_assert(sizeof(DecalEvalRecord) == 144);

// What every job knows about the frame's decals: plain numbers of its parameter block.
struct DecalLayout {
  std::uint32_t count = 0;  // table entries
  Ea cullTableEa = 0, evalTableEa = 0;
  bool onSelf = false;  // ApplySettings::decalOnSelf
  // Per tile: 1 where some decal's screen rectangle overlaps it (the PPU's binning).
  std::vector<std::uint8_t> tileHasDecal;

  bool reaches(std::uint32_t tile) const {
    return tile < tileHasDecal.size() && tileHasDecal[tile] != 0;
  }
};

}  // namespace aof::spu
