#include "spu_sim/decal_pass.h"

#include <algorithm>
#include <array>
#include <optional>
#include <sstream>

#include "spu_sim/block_cull.h"
#include "spu_sim/compute_segment.h"
#include "spu_sim/decal_kernels.h"
#include "spu_sim/decal_table.h"
#include "spu_sim/dma_list.h"
#include "spu_sim/dxt5_decode.h"

namespace aof::spu {
namespace {

constexpr std::uint32_t kTagDecalInputs = 8;  // cull table, records
constexpr std::uint32_t kTagDecalBlocks = 9;

// Windows over the touched texels, each of at most `budget` bytes of blocks, decoded texels
// and list: the whole when it fits, else bands of block rows, else of block rows and columns.
std::vector<DecalWindow> planDecalWindows(const TexelWindow& touched, std::uint32_t budget,
                                          const std::string& name) {
  const std::uint32_t bx0 = touched.x0 / 4, bx1 = touched.x1 / 4, by0 = touched.y0 / 4,
                      by1 = touched.y1 / 4;
  const std::uint32_t nx = bx1 - bx0 + 1, ny = by1 - by0 + 1;
  auto bytes = [](std::uint32_t wx, std::uint32_t wy) {
    return wx * wy * (kDxt5BlockBytes + 16 * kDxt5TexelBytes) +
           wy * static_cast<std::uint32_t>(sizeof(DmaListElement)) + 256;
  };
  // Own kx by ky blocks; a window needs one more block row and column unless it is the whole.
  auto need = [&](std::uint32_t kx, std::uint32_t ky) {
    return bytes(std::min(kx + (kx < nx), nx), std::min(ky + (ky < ny), ny));
  };
  std::uint32_t kx = nx, ky = ny;
  while (ky > 1 && need(kx, ky) > budget) --ky;
  while (kx > 1 && need(kx, ky) > budget) --kx;
  if (need(kx, ky) > budget) {
    std::ostringstream message;
    message << "local store overflow: " << name << " needs " << need(kx, ky)
            << " bytes for a window of " << std::min(kx + 1, nx) << "x" << std::min(ky + 1, ny)
            << " DXT5 blocks and their texels, and only " << budget << " bytes are free";
    throw LocalStoreOverflow(message.str());
  }
  std::vector<DecalWindow> out;
  for (std::uint32_t cy = by0; cy <= by1; cy += ky)
    for (std::uint32_t cx = bx0; cx <= bx1; cx += kx) {
      DecalWindow w;
      const std::uint32_t ownBx1 = std::min(cx + kx - 1, bx1), ownBy1 = std::min(cy + ky - 1, by1);
      w.ownX0 = 4 * cx;
      w.ownX1 = 4 * ownBx1 + 3;
      w.ownY0 = 4 * cy;
      w.ownY1 = 4 * ownBy1 + 3;
      w.x0 = 4 * cx;
      w.x1 = 4 * std::min(ownBx1 + 1, bx1) + 3;
      w.y0 = 4 * cy;
      w.y1 = 4 * std::min(ownBy1 + 1, by1) + 3;
      out.push_back(w);
    }
  return out;
}

}  // namespace

template <SpuMachine B>
DecalPassSummary runDecalPass(B& b, Mfc& mfc, const FrameLayout& frame, const DecalTile& tile,
                              TileView& view, const KernelCosts* costs,
                              const std::function<void()>& fetchNormals) {
  DecalPassSummary summary;
  const DecalLayout& decals = frame.decals;
  if (decals.count == 0 || !tile.bounds.any || !decals.reaches(tile.tile)) return summary;
  LocalStore& ls = mfc.localStore();
  using M = Unrolled<B, kUnroll>;
  M unrolled(b);  // the fields' kernels' machine
  Segments<B> segment(b, mfc, costs);

  // ---- the decal cull table, then the rectangle and frustum tests --------------------------
  const std::uint32_t cullBytes =
      decals.count * static_cast<std::uint32_t>(sizeof(FieldCullRecord));
  // Everything the pass allocates is scratch, freed at its end (the normals and classes it
  // may fetch for the fields too excepted).
  std::uint32_t start = ls.mark();
  const LsBuffer cullTable = ls.allocate("decal cull table", cullBytes, 128);
  const std::uint32_t listElements = ceilDiv(cullBytes, kMaxDmaTransferBytes);
  const LsBuffer lists = ls.allocate("decal DMA lists", listElements * sizeof(DmaListElement), 16);
  {
    std::vector<DmaListElement> list;
    appendChunks(list, decals.cullTableEa, cullBytes);
    mfc.getl(cullTable, 0, highWord(decals.cullTableEa), placeList(ls, lists, 0, list),
             kTagDecalInputs, "decal cull table");
    mfc.waitTags(1u << kTagDecalInputs);
    summary.tableBytes += cullBytes;
  }
  const std::span<const FieldCullRecord> table = ls.span<const FieldCullRecord>(cullTable);
  const std::span<const std::byte> tableBytes = ls.span<const std::byte>(cullTable);
  struct Survivor {
    std::uint32_t entry;
    PassRange range;
    std::vector<PassRange> blocks;  // the culling blocks of range it may reach, in runs
  };
  std::vector<Survivor> survivors;
  summary.decalsTested = decals.count;
  CullTally tally;
  segment(
      "cull " + std::to_string(decals.count) + " decals",
      [&] {
        for (std::uint32_t e = 0; e < decals.count; ++e) {
          const PassRange range = passRange(table[e], tile);
          const Cull c = tally.add(
              cullEntry(unrolled, range.rows() == 0,
                        tableBytes.subspan(e * sizeof(FieldCullRecord), sizeof(FieldCullRecord)),
                        tile.frustum));
          if (c == Cull::Hit) survivors.push_back({e, range, {}});
        }
      },
      [&](const KernelCosts& k) { return k.tileCull.cycles(tally); });
  for (const Survivor& s : survivors)
    summary.rectanglePixels +=
        std::uint64_t{s.range.rows()} * s.range.iterations() * kIterationPixels;
  // Culled again per block, as the fields are: a decal's kernels run only over the blocks that
  // may reach its region.
  if (!survivors.empty())
    cullPerBlock(unrolled, segment, ls, tile, view, tableBytes, survivors,
                 "decal block depth bounds", "decals");
  summary.decalsSurvived = static_cast<std::uint32_t>(survivors.size());
  summary.lsPeak = ls.used();
  ls.release(start);
  summary.cycles = segment.recorded();
  if (survivors.empty()) return summary;
  if (view.normal.empty() || view.ids.empty()) fetchNormals();
  start = ls.mark();

  // ---- the survivors' records --------------------------------------------------------------
  const LsBuffer records =
      ls.allocate("decal records", survivors.size() * sizeof(DecalEvalRecord), 128);
  {
    std::vector<DmaListElement> list;
    for (const Survivor& s : survivors)
      list.push_back({static_cast<std::uint32_t>(sizeof(DecalEvalRecord)),
                      lowWord(decals.evalTableEa + Ea{s.entry} * sizeof(DecalEvalRecord))});
    const LsBuffer recordList =
        ls.allocate("decal record DMA list", list.size() * sizeof(DmaListElement), 16);
    mfc.getl(records, 0, highWord(decals.evalTableEa), placeList(ls, recordList, 0, list),
             kTagDecalInputs, "decal records");
    mfc.waitTags(1u << kTagDecalInputs);
    summary.tableBytes += survivors.size() * sizeof(DecalEvalRecord);
  }
  const std::span<const std::byte> recordBytes = ls.span<const std::byte>(records);
  const std::span<const DecalEvalRecord> recordOf = ls.span<const DecalEvalRecord>(records);

  for (std::uint32_t s = 0; s < survivors.size(); ++s) {
    const DecalEvalRecord& rec = recordOf[s];
    const std::string name = "decal " + std::to_string(rec.decal);
    const std::span<const std::byte> record =
        recordBytes.subspan(s * sizeof(DecalEvalRecord), sizeof(DecalEvalRecord));
    std::optional<DecalConstants<M>> constants;
    TexelWindow touched;
    const std::vector<PassRange>& blocks = survivors[s].blocks;
    segment(
        name + ": touched texels",
        [&] {
          constants.emplace(unrolled, record, decals.onSelf, view.idLead);
          touched = touchedTexels(unrolled, *constants, view, blocks);
        },
        [&](const KernelCosts& k) { return k.decal.touchedCycles(blocks, touched.blocks); });
    if (!touched.any) continue;
    for (const PassRange& r : touched.blocks)
      summary.pixelsEvaluated += std::uint64_t{r.rows()} * r.iterations() * kIterationPixels;
    // Scratch for this decal, freed when it is done: one slot for the largest window.
    const std::uint32_t mark = ls.mark();
    const std::uint32_t free = ls.capacity() - ls.used();
    const std::vector<DecalWindow> windows = planDecalWindows(touched, free, name);
    std::uint32_t slotBlocks = 0, slotRows = 0;
    for (const DecalWindow& w : windows) {
      slotBlocks = std::max(slotBlocks, w.blocksX() * w.blocksY());
      slotRows = std::max(slotRows, w.blocksY());
    }
    const LsBuffer blockList =
        ls.allocate(name + " block DMA list", slotRows * sizeof(DmaListElement), 16);
    const LsBuffer dxt5 = ls.allocate(name + " DXT5 blocks", slotBlocks * kDxt5BlockBytes, 128);
    const LsBuffer texels =
        ls.allocate(name + " decoded texels", slotBlocks * 16 * kDxt5TexelBytes, 128);
    summary.lsPeak = std::max(summary.lsPeak, ls.used());
    for (const DecalWindow& w : windows) {
      // The window's block rows and columns: one list element per block row.
      const std::uint32_t nx = w.blocksX(), ny = w.blocksY();
      const std::string label = windows.size() == 1
                                    ? name
                                    : name + " blocks " + std::to_string(w.x0 / 4) + "-" +
                                          std::to_string(w.x1 / 4) + " x " +
                                          std::to_string(w.y0 / 4) + "-" + std::to_string(w.y1 / 4);
      std::vector<DmaListElement> list;
      for (std::uint32_t by = w.y0 / 4; by < w.y0 / 4 + ny; ++by)
        appendChunks(list, rec.blocksEa + Ea{by} * rec.blockPitch + Ea{w.x0 / 4} * kDxt5BlockBytes,
                     nx * kDxt5BlockBytes);
      mfc.getl(dxt5, 0, highWord(rec.blocksEa), placeList(ls, blockList, 0, list), kTagDecalBlocks,
               label + " blocks");
      mfc.waitTags(1u << kTagDecalBlocks);
      summary.blocksFetched += nx * ny;
      summary.blockBytes += nx * ny * kDxt5BlockBytes;
      const std::uint32_t rowPitch = 4 * nx * kDxt5TexelBytes;
      segment(
          label + ": decode " + std::to_string(nx * ny) + " DXT5 blocks",
          [&] {
            const std::span<const std::byte> in = ls.span<const std::byte>(dxt5);
            const std::span<std::byte> out = ls.span<std::byte>(texels);
            for (std::uint32_t y = 0; y < ny; ++y)
              for (std::uint32_t x = 0; x < nx; ++x)
                decodeDxt5Block(reinterpret_cast<const std::uint8_t*>(in.data()) +
                                    (y * nx + x) * kDxt5BlockBytes,
                                reinterpret_cast<std::uint8_t*>(out.data()) + 4 * y * rowPitch +
                                    4 * x * kDxt5TexelBytes,
                                rowPitch);
            chargeDxt5Decode(b, nx * ny);
          },
          [&](const KernelCosts& k) { return k.decal.decode.cycles(1, nx * ny); });
      segment(
          label + ": evaluate",
          [&] {
            evaluateDecal(unrolled, *constants, view, touched.blocks,
                          ls.span<const std::byte>(texels), w);
          },
          [&](const KernelCosts& k) { return k.decal.evaluateCycles(touched.blocks); });
      ++summary.windows;
    }
    ls.release(mark);
    ++summary.decalsApplied;
  }
  ls.release(start);
  summary.cycles = segment.recorded();
  return summary;
}

template DecalPassSummary runDecalPass<NativeMachine>(NativeMachine&, Mfc&, const FrameLayout&,
                                                      const DecalTile&, TileView&,
                                                      const KernelCosts*,
                                                      const std::function<void()>&);
template DecalPassSummary runDecalPass<CountingMachine>(CountingMachine&, Mfc&, const FrameLayout&,
                                                        const DecalTile&, TileView&,
                                                        const KernelCosts*,
                                                        const std::function<void()>&);

}  // namespace aof::spu
