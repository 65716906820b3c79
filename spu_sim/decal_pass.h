// AO decals in a tile job (docs/spu-engine.md, "Decals"): the decals that reach the tile are
// culled against its frustum and depth bounds, the DXT5 blocks its receivers touch come in
// by DMA, are decoded in the local store, and each decal's occlusion is multiplied into the
// AO product, as apply/decal_eval.cpp states it. Like the fields, a decal is culled again per
// culling block (kBlockRows rows of one iteration) against each block's frustum and depth
// range, and the evaluate pass runs only over the blocks where the touched-texels pass found a
// receiver the decal covers. The kernels (decal_kernels.h) run an iteration (16 pixels) at a
// time, unrolled kUnroll times, on the job's machine: natively with the cycles from the cost
// model (kernel_costs.h), or counted on the CountingMachine.
#pragma once

#include <cstdint>
#include <functional>

#include "spu_sim/dma.h"
#include "spu_sim/tile_job.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

struct DecalTile {
  std::uint32_t tile = 0, x0 = 0, y0 = 0, width = 0, height = 0;
  DepthBounds bounds;
  TileFrustum frustum;
};

struct DecalPassSummary {
  std::uint32_t decalsTested = 0, decalsSurvived = 0, decalsApplied = 0;
  std::uint32_t blocksFetched = 0;
  std::uint64_t blockBytes = 0;  // DXT5 blocks moved
  std::uint64_t tableBytes = 0;  // cull table and evaluation records moved
  std::uint64_t cycles = 0;      // of the pass's compute segments
  std::uint32_t windows = 0;     // pieces of decals fetched, decoded and evaluated
  // Pixels (16 per iteration) in the tile-culled decals' rectangles, and those of the blocks
  // the evaluate passes ran over (per decal, not per window).
  std::uint64_t rectanglePixels = 0, pixelsEvaluated = 0;
  std::uint32_t lsPeak = 0;  // local store in use at the pass's fullest, reserve included
};

// Runs the decals of one tile. `fetchNormals` is called (once, before any decal pass reads
// them) when view.normal or view.ids is empty; its buffers stay allocated, the pass's own are
// freed when it returns (the peak is in the summary). A decal whose touched blocks and their
// decoded texels do not fit the free store is fetched in windows; LocalStoreOverflow when not
// even a window of 2 x 2 blocks fits.
// `costs` as for runTileJob: needed with the NativeMachine, unused with the CountingMachine.
template <SpuMachine B>
DecalPassSummary runDecalPass(B& machine, Mfc& mfc, const FrameLayout& frame, const DecalTile& tile,
                              TileView& view, const KernelCosts* costs,
                              const std::function<void()>& fetchNormals);

}  // namespace aof::spu
