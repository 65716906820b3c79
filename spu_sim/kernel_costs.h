// SPU cycles of the tile loops without counting every job: each loop is branch-free, so its
// count is fixed + rows * (perRow + iterations * perIteration) for every tile, and the three
// numbers are measured once per loop by running it on the CountingMachine over 1 x 2, 1 x 3
// and 2 x 3 iterations (steady state from the second iteration on).
#pragma once

#include <cstdint>
#include <span>

#include "spu_sim/simd_timing.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

struct LoopCost {
    std::int64_t fixed = 0;
    std::int64_t perRow = 0;
    std::int64_t perIteration = 0;

    std::uint64_t cycles(std::uint64_t rows, std::uint64_t iterationsPerRow) const {
        const std::int64_t c = fixed + static_cast<std::int64_t>(rows) *
                                           (perRow + static_cast<std::int64_t>(iterationsPerRow) * perIteration);
        return c > 0 ? static_cast<std::uint64_t>(c) : 0;
    }
};

struct KernelCosts {
    Occlusion model = Occlusion::Cap;
    LoopCost depthBounds;
    LoopCost touchedVoxels;
    LoopCost evaluate;  // over one range; each further range adds evaluateRange
    std::int64_t evaluateRange = 0;
    // Per culling block: blocks (of one block row) x rows in the block, as LoopCost's rows x
    // iterations; each further block row adds nothing but its blocks.
    LoopCost blockBounds;
    std::uint64_t blockFrustum = 0;  // a block's frustum from its depth bounds
    LoopCost pack;                   // rows counted in groups of kUnroll
    LoopCost fill;                   // likewise
    // What the loops' closing branch and reductions cost more (or less) when the tile has no
    // receiver, or a streamed field's box holds none of its receivers.
    std::int64_t emptyTile = 0, untouchedField = 0;
    // Culling, per field: the screen-rectangle test (scalar), then the frustum test.
    std::uint64_t rectangleMiss = 0, rectangleHit = 0;
    std::uint64_t frustumMiss = 0, frustumHit = 0;

    std::uint64_t evaluateCycles(std::span<const PassRange> ranges) const {
        std::int64_t c = evaluate.fixed + static_cast<std::int64_t>(ranges.size() - 1) * evaluateRange;
        for (const PassRange& r : ranges)
            c += static_cast<std::int64_t>(r.rows()) *
                 (evaluate.perRow + static_cast<std::int64_t>(r.iterations()) * evaluate.perIteration);
        return c > 0 ? static_cast<std::uint64_t>(c) : 0;
    }

    static KernelCosts calibrate(Occlusion model, const SimdTimingTable& timing = {});
};

}  // namespace aof::spu
