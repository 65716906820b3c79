// One tile job: the program an SPU runs for a tile of the screen, talking to main memory only
// through its Mfc (docs/spu-engine.md, "The job program").
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "spu_sim/decal_table.h"
#include "spu_sim/dma.h"
#include "spu_sim/kernel_costs.h"
#include "spu_sim/simd.h"
#include "spu_sim/texture_windows.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

// The buffer sizes of the frame's largest tile (largestTileBuffers): what a job holds for the
// next job's input and the previous job's AO bytes, whatever its own tiles.
struct TileBuffers {
  std::uint32_t height = 0, inputStride = 0, classStride = 0, aoStride = 0, aoElements = 0;
};

// Where a frame lives in main memory and what every job knows about it: plain numbers a
// job's parameter block would carry.
struct FrameLayout {
  std::uint32_t width = 0, height = 0;
  std::uint32_t tile = 64;
  // A job covers a rectangle of jobTilesX x jobTilesY tiles (fewer at the right and bottom
  // edges), one tile after another, and fetches each field's records and whole texture once
  // for all of them (docs/spu-engine.md, "Jobs over several tiles").
  std::uint32_t jobTilesX = 1, jobTilesY = 1;
  Ea depthEa = 0, normalEa = 0, classEa = 0, aoEa = 0;
  std::uint32_t depthPitch = 0, normalPitch = 0, classPitch = 0, aoPitch = 0;  // bytes per row
  Ea cullTableEa = 0, evalTableEa = 0;
  std::uint32_t fieldCount = 0;  // in the table
  float rayScaleX = 0, rayBiasX = 0, rayScaleY = 0, rayBiasY = 0;
  FieldPassSettings settings;
  // Normals and classes arrive with the depth, double-buffered (true), or only for a tile
  // where a field survives culling (false).
  bool prefetchNormals = true;
  // Per tile: 1 where some field's screen rectangle overlaps the tile, as the PPU bins them
  // when it builds the job list; a tile without one fetches nothing. Empty: every tile culls.
  std::vector<std::uint8_t> tileCandidates;
  DecalLayout decals;       // the decal table (decal_table.h); tileCandidates leaves out its tiles
  TileBuffers largestTile;  // the PPU sets it once per frame: largestTileBuffers(*this)

  std::uint32_t tilesX() const { return (width + tile - 1) / tile; }
  std::uint32_t tilesY() const { return (height + tile - 1) / tile; }
  std::uint32_t tileCount() const { return tilesX() * tilesY(); }
  std::uint32_t jobsX() const { return (tilesX() + jobTilesX - 1) / jobTilesX; }
  std::uint32_t jobsY() const { return (tilesY() + jobTilesY - 1) / jobTilesY; }
  std::uint32_t jobCount() const { return jobsX() * jobsY(); }
  // The tiles (row-major indices) of a job, in the order it runs them.
  std::vector<std::uint32_t> tilesOfJob(std::uint32_t job) const {
    std::vector<std::uint32_t> out;
    const std::uint32_t tx0 = job % jobsX() * jobTilesX, ty0 = job / jobsX() * jobTilesY;
    for (std::uint32_t ty = ty0; ty < std::min(ty0 + jobTilesY, tilesY()); ++ty)
      for (std::uint32_t tx = tx0; tx < std::min(tx0 + jobTilesX, tilesX()); ++tx)
        out.push_back(ty * tilesX() + tx);
    return out;
  }
};

// What a job did, beyond its trace: over all its tiles.
struct TileJobSummary {
  std::uint32_t x0 = 0, y0 = 0, width = 0, height = 0;  // the pixels of its tiles
  std::uint32_t tiles = 0;
  std::uint32_t emptyTiles = 0, tilesWithFields = 0, tilesWithDecals = 0;
  bool empty = false;              // no receiver: nothing culled, fetched or evaluated
  bool noCandidates = false;       // no field's screen rectangle reaches it: nothing fetched
  std::uint32_t fieldsTested = 0;  // table entries culled against the tile
  std::uint32_t fieldsSurvived = 0;
  std::uint32_t fieldsStreamed = 0;  // too large for the texture budget: fetched in windows
  std::uint32_t texturePieces = 0;   // whole textures and windows evaluated (fetched or reused)
  std::uint64_t textureBytes = 0;
  std::uint64_t pixelFieldsEvaluated = 0;
  std::uint32_t blocksTested = 0, blocksCulled = 0;  // field x culling-block tests
  // Whole textures and records a later tile of the job used again rather than fetching them.
  std::uint32_t texturesReused = 0, recordsReused = 0;
  std::uint64_t textureBytesReused = 0;
  std::uint32_t decalsSurvived = 0;  // decals culled in (decal_pass.h)
  std::uint32_t decalsApplied = 0;   // of those, with a covered receiver: fetched and evaluated
  std::uint32_t decalBlocksFetched = 0;
  std::uint64_t decalBlockBytes = 0;  // DXT5 decal blocks fetched
  std::uint64_t decalTableBytes = 0;  // decal cull table and evaluation records fetched
  std::uint64_t decalCycles = 0;      // compute of the decal pass
  std::uint64_t decalRectanglePixels = 0, decalPixelsEvaluated = 0;  // DecalPassSummary
  std::uint32_t lsHighWater = 0;                                     // reserve included
};

// Over every tile of the frame, the largest of each buffer dimension.
TileBuffers largestTileBuffers(const FrameLayout& frame);

// Runs job `job` (FrameLayout::tilesOfJob) on `machine`. With the CountingMachine every
// compute segment is counted; with the NativeMachine `costs` gives the cycles. `fieldNames`
// (per table entry) only labels the trace. Throws LocalStoreOverflow when the job's buffers
// do not fit, DmaError for a broken MFC rule.
template <SpuMachine B>
TileJobSummary runTileJob(B& machine, Mfc& mfc, const FrameLayout& frame, std::uint32_t job,
                          const KernelCosts* costs, std::span<const std::string> fieldNames);

}  // namespace aof::spu
