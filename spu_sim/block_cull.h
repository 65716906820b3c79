// The second cull of a tile job, shared by the fields and the decals: the entries that survived
// the tile's frustum are tested again per culling block (kBlockRows rows by one iteration)
// against the block's frustum and depth bounds, so that their kernels run only over the blocks
// they may reach.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spu_sim/compute_segment.h"
#include "spu_sim/dma_list.h"
#include "spu_sim/field_table.h"
#include "spu_sim/kernel_costs.h"
#include "spu_sim/local_store.h"
#include "spu_sim/tile_kernels.h"
#include "spu_sim/unrolled_machine.h"

namespace aof::spu {

// Tile: the tile's first pixel and size (x0, y0, width, height). S: a survivor with its cull
// table `entry`, its screen `range` and the `blocks` it may reach (filled here, in runs of a
// block row). A survivor that reaches no block is dropped. The block bounds are allocated in
// the local store and left there, for the caller to release with its scratch. `what` names
// the survivors in the segment's label ("fields", "decals"). Returns the culls' decisions.
template <SpuMachine B, class Tile, class S>
CullTally cullPerBlock(Unrolled<B, kUnroll>& m, Segments<B>& segment, LocalStore& ls,
                       const Tile& tile, const TileView& view,
                       std::span<const std::byte> tableBytes, std::vector<S>& survivors,
                       std::string_view boundsLabel, std::string_view what) {
  PassRange all = survivors.at(0).range;
  for (const S& s : survivors) {
    all.rowBegin = std::min(all.rowBegin, s.range.rowBegin);
    all.rowEnd = std::max(all.rowEnd, s.range.rowEnd);
    all.iterationBegin = std::min(all.iterationBegin, s.range.iterationBegin);
    all.iterationEnd = std::max(all.iterationEnd, s.range.iterationEnd);
  }
  const std::uint32_t br0 = all.rowBegin / kBlockRows, br1 = ceilDiv(all.rowEnd, kBlockRows);
  const LsBuffer blockBounds = ls.allocate(
      std::string(boundsLabel), ceilDiv(tile.height, kBlockRows) * view.iterations * 16, 16);
  auto rowsOf = [&](std::uint32_t br) {
    return std::min(tile.height, (br + 1) * kBlockRows) - br * kBlockRows;
  };
  segment(
      boundsLabel,
      [&] {
        blockBoundsPass(m, view, ls.span<std::byte>(blockBounds), br0, br1, all.iterationBegin,
                        all.iterationEnd);
      },
      [&](const KernelCosts& k) {
        return k.blockBoundsCycles(br0, br1, all.iterations(), rowsOf);
      });
  const std::span<const float> boundsFloats = ls.span<const float>(blockBounds);
  const std::span<const std::byte> boundsBytes = ls.span<const std::byte>(blockBounds);
  CullTally tally;
  segment(
      "cull " + std::to_string(survivors.size()) + " " + std::string(what) + " per block",
      [&] {
        for (S& s : survivors)
          for (std::uint32_t br = s.range.rowBegin / kBlockRows; br * kBlockRows < s.range.rowEnd;
               ++br) {
            const std::uint32_t rowBegin = std::max(s.range.rowBegin, br * kBlockRows);
            const std::uint32_t rowEnd = std::min(s.range.rowEnd, (br + 1) * kBlockRows);
            for (std::uint32_t i = s.range.iterationBegin; i < s.range.iterationEnd; ++i) {
              const std::size_t at = 4 * (std::size_t{br} * view.iterations + i);
              BlockFrustumInputs in;
              in.bounds = boundsBytes.subspan(4 * at, 16);
              in.x0 = static_cast<float>(tile.x0 + i * kIterationPixels);
              in.x1 = static_cast<float>(tile.x0 +
                                         std::min(tile.width, (i + 1) * kIterationPixels) - 1);
              in.y0 = static_cast<float>(tile.y0 + br * kBlockRows);
              in.y1 = static_cast<float>(tile.y0 + br * kBlockRows + rowsOf(br) - 1);
              in.rayScaleX = view.rayScaleX;
              in.rayBiasX = view.rayBiasX;
              in.rayScaleY = view.rayScaleY;
              in.rayBiasY = view.rayBiasY;
              const bool empty = !(boundsFloats[at] < kNotReceiverDepth);
              const Cull c = tally.add(cullBlock(
                  m, empty, in,
                  tableBytes.subspan(s.entry * sizeof(FieldCullRecord), sizeof(FieldCullRecord))));
              if (c != Cull::Hit) continue;
              if (!s.blocks.empty() && s.blocks.back().rowBegin == rowBegin &&
                  s.blocks.back().iterationEnd == i)
                ++s.blocks.back().iterationEnd;
              else
                s.blocks.push_back({rowBegin, rowEnd, i, i + 1});
            }
          }
      },
      [&](const KernelCosts& k) { return k.blockCull.cycles(tally); });
  std::erase_if(survivors, [](const S& s) { return s.blocks.empty(); });
  return tally;
}

}  // namespace aof::spu
