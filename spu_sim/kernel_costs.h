// SPU cycles of the tile loops without counting every job: each loop is branch-free, so its
// count is fixed + rows * (perRow + iterations * perIteration) for every tile, and the three
// numbers are measured once per loop by running it on the CountingMachine over 1 x 2, 1 x 3
// and 2 x 3 iterations (steady state from the second iteration on).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <span>

#include "spu_sim/simd_timing.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

struct LoopCost {
  std::int64_t fixed = 0;
  std::int64_t perRow = 0;
  std::int64_t perIteration = 0;

  std::uint64_t cycles(std::uint64_t rows, std::uint64_t iterationsPerRow) const {
    const std::int64_t c =
        fixed + static_cast<std::int64_t>(rows) *
                    (perRow + static_cast<std::int64_t>(iterationsPerRow) * perIteration);
    return c > 0 ? static_cast<std::uint64_t>(c) : 0;
  }
};

// Over a list of ranges: fixed + each further range's perRange + each range's rows * (perRow +
// iterations * perIteration).
inline std::int64_t rangesCycles(const LoopCost& loop, std::int64_t perRange,
                                 std::span<const PassRange> ranges) {
  std::int64_t c = loop.fixed + static_cast<std::int64_t>(ranges.size() - 1) * perRange;
  for (const PassRange& r : ranges)
    c += static_cast<std::int64_t>(r.rows()) *
         (loop.perRow + static_cast<std::int64_t>(r.iterations()) * loop.perIteration);
  return c;
}

// The decisions of a cull loop (tile_kernels.h, cullEntry and cullBlock), in order. A miss
// mispredicts its branch, which leaves the pipeline drained; a hit leaves results in flight
// that the next entry overlaps: so an entry's cycles depend on its decision and on whether
// the one before was a hit, and nothing else.
struct CullTally {
  std::array<std::uint64_t, 3> decisions{}, afterHit{};  // by Cull
  bool lastHit = false;

  Cull add(Cull c) {
    const auto k = static_cast<std::size_t>(c);
    ++decisions[k];
    if (lastHit) ++afterHit[k];
    lastHit = c == Cull::Hit;
    return c;
  }
  std::uint64_t count(Cull c) const { return decisions[static_cast<std::size_t>(c)]; }
};

struct CullCosts {
  std::array<std::int64_t, 3> first{};     // an entry's cycles from a drained pipeline, by Cull
  std::array<std::int64_t, 3> afterHit{};  // its cycles after a hit

  std::uint64_t cycles(const CullTally& t) const {
    std::int64_t c = 0;
    for (std::size_t k = 0; k < 3; ++k)
      c += static_cast<std::int64_t>(t.decisions[k] - t.afterHit[k]) * first[k] +
           static_cast<std::int64_t>(t.afterHit[k]) * afterHit[k];
    return c > 0 ? static_cast<std::uint64_t>(c) : 0;
  }
};

// The decal pass's own loops (decal_pass.cpp, decal_kernels.h); its culls cost what the
// fields' do.
struct DecalCosts {
  // The decal's constants and the touched-texels pass over its culling blocks' runs (as
  // rangesCycles), then per block the test whether it holds a covered receiver (a block
  // without one mispredicts its branch), then the reductions of the texel window, or
  // `untouched` more when no receiver is covered.
  LoopCost touched;
  std::int64_t touchedRange = 0, coveredBlock = 0, uncoveredBlock = 0, untouched = 0;
  LoopCost evaluate;  // over one range; each further range adds evaluateRange
  std::int64_t evaluateRange = 0;
  LoopCost decode;  // DXT5 blocks, as iterations of one row

  // `ranges`: the blocks the pass ran over; covered: those holding a covered receiver.
  std::uint64_t touchedCycles(std::span<const PassRange> ranges,
                              std::span<const PassRange> covered) const {
    std::int64_t checked = 0, hits = 0;
    for (const PassRange& r : ranges) checked += r.iterations();
    for (const PassRange& r : covered) hits += r.iterations();
    const std::int64_t c = rangesCycles(touched, touchedRange, ranges) + hits * coveredBlock +
                           (checked - hits) * uncoveredBlock + (hits == 0 ? untouched : 0);
    return c > 0 ? static_cast<std::uint64_t>(c) : 0;
  }
  std::uint64_t evaluateCycles(std::span<const PassRange> ranges) const {
    const std::int64_t c = rangesCycles(evaluate, evaluateRange, ranges);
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
  LoopCost pack;  // rows counted in groups of kUnroll
  LoopCost fill;  // likewise
  // What the loops' closing branch and reductions cost more (or less) when the tile has no
  // receiver, or a streamed field's box holds none of its receivers.
  std::int64_t emptyTile = 0, untouchedField = 0;
  // Culling, fields and decals alike: the table against the tile (cullEntry), then the
  // survivors against each culling block (cullBlock).
  CullCosts tileCull, blockCull;
  DecalCosts decal;

  std::uint64_t evaluateCycles(std::span<const PassRange> ranges) const {
    const std::int64_t c = rangesCycles(evaluate, evaluateRange, ranges);
    return c > 0 ? static_cast<std::uint64_t>(c) : 0;
  }
  // The block bounds of block rows [br0, br1), each of `blocks` blocks of rowsOf(br) rows.
  std::uint64_t blockBoundsCycles(std::uint32_t br0, std::uint32_t br1, std::uint32_t blocks,
                                  const std::function<std::uint32_t(std::uint32_t)>& rowsOf) const {
    std::uint64_t c = 0;
    for (std::uint32_t br = br0; br < br1; ++br)
      c += blockBounds.cycles(blocks, rowsOf(br)) - (br > br0 ? blockBounds.fixed : 0);
    return c;
  }
  static KernelCosts calibrate(Occlusion model, const SimdTimingTable& timing = {});
};

}  // namespace aof::spu
