#include "spu_sim/tile_job.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "spu_sim/block_cull.h"
#include "spu_sim/compute_segment.h"
#include "spu_sim/decal_pass.h"
#include "spu_sim/dma_list.h"

namespace aof::spu {
namespace {

constexpr std::uint32_t kTagInputs = 0;
constexpr std::uint32_t kTagFieldInputs = 1;  // normals, classes, records
constexpr std::uint32_t kTagTexture = 2;      // and 3: the two texture slots
constexpr std::uint32_t kTagOutput = 4;

std::uint32_t roundUp(std::uint32_t v, std::uint32_t a) {
  return (v + a - 1) / a * a;
}

// How a tile's rows sit in the local store (tile_kernels.h, TileView).
struct TileGeometry {
  std::uint32_t x0, y0, width, height;
  std::uint32_t iterations;
  std::uint32_t inputStride;
  std::uint32_t classStride, classLead;
  std::uint32_t accStride;
  std::uint32_t aoStride, aoLead, aoQuadwords;
  std::uint32_t spareRows;  // of the AO product and bytes, for the pack loop's copies
};

TileGeometry tileGeometry(const FrameLayout& f, std::uint32_t job) {
  TileGeometry g{};
  g.x0 = (job % f.tilesX()) * f.tile;
  g.y0 = (job / f.tilesX()) * f.tile;
  g.width = std::min(f.tile, f.width - g.x0);
  g.height = std::min(f.tile, f.height - g.y0);
  g.iterations = ceilDiv(g.width, kIterationPixels);
  g.inputStride = g.iterations * kIterationBytes;
  g.classLead = (g.x0 * 2) % 16;
  g.classStride = g.iterations * kIterationClassBytes + 16;
  g.aoLead = g.x0 % 16;
  g.aoQuadwords = ceilDiv(g.aoLead + g.width, 16);
  g.aoStride = g.aoQuadwords * 16;
  g.accStride = roundUp(
      std::max(kAccLeadBytes + g.iterations * kIterationBytes, (4 * g.aoQuadwords + 3) * 16), 16);
  g.spareRows = roundUp(g.height, kUnroll) - g.height;
  return g;
}

// The tile's frustum, widened a little so that float rounding can only keep a field.
TileFrustum tileFrustum(const FrameLayout& f, const TileGeometry& g, const DepthBounds& depth) {
  const float xa = g.x0 * f.rayScaleX + f.rayBiasX;
  const float xb = (g.x0 + g.width - 1) * f.rayScaleX + f.rayBiasX;
  const float ya = g.y0 * f.rayScaleY + f.rayBiasY;
  const float yb = (g.y0 + g.height - 1) * f.rayScaleY + f.rayBiasY;
  auto widen = [](float v) { return 1e-4f * (1.0f + std::abs(v)); };
  TileFrustum t;
  t.rxMin = std::min(xa, xb) - widen(xa);
  t.rxMax = std::max(xa, xb) + widen(xb);
  t.ryMin = std::min(ya, yb) - widen(ya);
  t.ryMax = std::max(ya, yb) + widen(yb);
  t.dMin = depth.min * (1.0f - 1e-4f);
  t.dMax = depth.max * (1.0f + 1e-4f);
  return t;
}

struct Survivor {
  std::uint32_t entry;  // in the table
  PassRange range;
  std::vector<PassRange> blocks;  // the culling blocks of range its box may touch, in runs
  Ea textureEa;
  std::uint32_t textureBytes;
};

struct Piece {
  std::uint32_t survivor;
  TextureWindow window;
  bool whole;
};

std::string fieldName(std::span<const std::string> names, std::uint32_t entry) {
  return entry < names.size() ? names[entry] : "field " + std::to_string(entry);
}

// The AO bytes out, left in flight: the next tile does not wait for them.
void putAoBytes(Mfc& mfc, const FrameLayout& frame, const TileGeometry& g,
                const LsBuffer& aoBytes) {
  LocalStore& ls = mfc.localStore();
  const Ea aoRow0 = frame.aoEa + Ea{g.y0} * frame.aoPitch + g.x0;
  if (g.aoLead == 0 && g.width % 16 == 0) {
    const LsBuffer aoList = ls.allocate("AO DMA list", g.height * sizeof(DmaListElement), 16);
    std::vector<DmaListElement> list;
    for (std::uint32_t r = 0; r < g.height; ++r)
      list.push_back({g.width, lowWord(aoRow0 + Ea{r} * frame.aoPitch)});
    mfc.putl(aoBytes, 0, highWord(aoRow0), placeList(ls, aoList, 0, list), kTagOutput, "AO bytes");
  } else {
    // A row that is not whole quadwords cannot follow the previous one in a single list
    // (LS and EA must agree mod 16 element by element): one list per row.
    std::vector<DmaListElement> row;
    appendAlignedPieces(row, aoRow0, g.width);
    const std::uint32_t perRow = static_cast<std::uint32_t>(row.size());
    const LsBuffer aoList =
        ls.allocate("AO DMA lists", g.height * perRow * sizeof(DmaListElement), 16);
    for (std::uint32_t r = 0; r < g.height; ++r) {
      row.clear();
      appendAlignedPieces(row, aoRow0 + Ea{r} * frame.aoPitch, g.width);
      mfc.putl(aoBytes, r * g.aoStride + g.aoLead, highWord(aoRow0),
               placeList(ls, aoList, r * perRow, row), kTagOutput,
               "AO bytes row " + std::to_string(r));
    }
  }
}

}  // namespace

void appendAlignedPieces(std::vector<DmaListElement>& out, Ea ea, std::uint32_t bytes) {
  auto smallPiece = [&](std::uint32_t limit) {
    for (std::uint32_t size : {8u, 4u, 2u, 1u})
      if (size <= limit && ea % size == 0) return size;
    return 1u;
  };
  while (bytes > 0 && ea % 16 != 0) {
    const std::uint32_t size = smallPiece(std::min<std::uint32_t>(bytes, 16 - ea % 16));
    out.push_back({size, lowWord(ea)});
    ea += size;
    bytes -= size;
  }
  const std::uint32_t body = bytes / 16 * 16;
  appendChunks(out, ea, body);
  ea += body;
  bytes -= body;
  while (bytes > 0) {
    const std::uint32_t size = smallPiece(bytes);
    out.push_back({size, lowWord(ea)});
    ea += size;
    bytes -= size;
  }
}

std::vector<TextureWindow> planTextureWindows(const FieldEvalRecord& field,
                                              const TouchedVoxels& touched,
                                              std::uint32_t budgetBytes, const std::string& name) {
  const std::uint32_t row = field.rowPitch, slice = field.slicePitch;
  const std::uint32_t ny = touched.y1 - touched.y0 + 1, nz = touched.z1 - touched.z0 + 1;
  auto elements = [&](std::uint32_t wy, std::uint32_t wz) {
    return wy == field.res[1] ? ceilDiv(wz * slice, kMaxDmaTransferBytes)
                              : wz * ceilDiv(wy * row, kMaxDmaTransferBytes);
  };
  std::uint32_t wy = ny;
  std::uint32_t wz = std::min(nz, budgetBytes / (ny * row));
  while (wz > 0 && elements(wy, wz) > kMaxTextureListElements) --wz;
  const std::uint32_t minZ = std::min(2u, nz), minY = std::min(2u, ny);
  if (wz < minZ) {
    wz = minZ;
    wy = std::min(ny, budgetBytes / (wz * row));
    while (wy > 0 && elements(wy, wz) > kMaxTextureListElements) --wy;
    if (wy < minY) {
      std::ostringstream message;
      message << "local store overflow: field '" << name << "' needs " << minY * minZ * row
              << " bytes for a window of " << minY << " rows by " << minZ << " slices, and only "
              << budgetBytes << " bytes are left for a texture slot";
      throw LocalStoreOverflow(message.str());
    }
  }
  // Consecutive windows share their boundary row/slice; each owns the pixels whose lower
  // corner lies before its last one (the final window owns up to the end).
  auto spans = [](std::uint32_t lo, std::uint32_t hi, std::uint32_t size) {
    std::vector<std::array<std::uint32_t, 4>> out;  // first, last, ownFirst, ownLast
    for (std::uint32_t s = lo;;) {
      const std::uint32_t e = std::min(s + size - 1, hi);
      out.push_back({s, e, s, e == hi ? hi : e - 1});
      if (e == hi) break;
      s = e;
    }
    return out;
  };
  std::vector<TextureWindow> windows;
  for (const auto& z : spans(touched.z0, touched.z1, wz))
    for (const auto& y : spans(touched.y0, touched.y1, wy)) {
      TextureWindow w;
      w.z0 = z[0];
      w.z1 = z[1];
      w.ownZ0 = z[2];
      w.ownZ1 = z[3];
      w.y0 = y[0];
      w.y1 = y[1];
      w.ownY0 = y[2];
      w.ownY1 = y[3];
      w.sliceBytes = (w.y1 - w.y0 + 1) * row;
      windows.push_back(w);
    }
  return windows;
}

std::vector<DmaListElement> textureWindowElements(const FieldEvalRecord& field,
                                                  const TextureWindow& w, Ea textureEa) {
  std::vector<DmaListElement> out;
  if (w.y0 == 0 && w.y1 + 1 == field.res[1]) {
    appendChunks(out, textureEa + Ea{w.z0} * field.slicePitch, w.bytes());
  } else {
    for (std::uint32_t z = w.z0; z <= w.z1; ++z)
      appendChunks(out, textureEa + Ea{z} * field.slicePitch + Ea{w.y0} * field.rowPitch,
                   w.sliceBytes);
  }
  return out;
}

template <SpuMachine B>
TileJobSummary runTileJob(B& machine, Mfc& mfc, const FrameLayout& frame, std::uint32_t job,
                          const KernelCosts* costs, std::span<const std::string> fieldNames) {
  Unrolled<B, kUnroll> m(machine);
  Segments<B> segment(machine, mfc, costs);
  LocalStore& ls = mfc.localStore();
  const TileGeometry g = tileGeometry(frame, job);
  TileJobSummary summary;
  summary.x0 = g.x0;
  summary.y0 = g.y0;
  summary.width = g.width;
  summary.height = g.height;

  // ---- no field's screen rectangle reaches the tile (the PPU's binning, one flag in the job's
  // parameters): nothing to fetch, cull or evaluate, and every AO byte is 255.
  if (!frame.tileCandidates.empty() && !frame.tileCandidates[job] && !frame.decals.reaches(job)) {
    summary.noCandidates = true;
    const LsBuffer aoBytes = ls.allocate("AO bytes", (g.height + g.spareRows) * g.aoStride, 128);
    ls.allocate("AO bytes (previous tile, in flight)", g.height * g.aoStride, 128);
    TileView view;
    view.ao = ls.span<std::byte>(aoBytes);
    view.rows = g.height;
    view.aoStride = g.aoStride;
    view.aoQuadwords = g.aoQuadwords;
    segment(
        "fill AO bytes", [&] { fillPass(m, view); },
        [&](const KernelCosts& k) {
          return k.fill.cycles(ceilDiv(g.height, kUnroll), g.aoQuadwords);
        });
    putAoBytes(mfc, frame, g, aoBytes);
    summary.lsHighWater = ls.used();
    return summary;
  }

  // ---- local store: the prefetchable inputs for this tile and the next (arriving meanwhile) --
  const bool prefetchNormals = frame.prefetchNormals;
  const std::uint32_t inputBytes = g.height * g.inputStride;
  const std::uint32_t classBytes = g.height * g.classStride;
  const std::uint32_t cullBytes =
      frame.fieldCount * static_cast<std::uint32_t>(sizeof(FieldCullRecord));
  const std::uint32_t inputListElements =
      (prefetchNormals ? 3 : 1) * g.height + ceilDiv(cullBytes, kMaxDmaTransferBytes);
  const LsBuffer depth = ls.allocate("depth", inputBytes, 128);
  LsBuffer normals, classes;
  if (prefetchNormals) {
    normals = ls.allocate("normals", inputBytes, 128);
    classes = ls.allocate("receiver classes", classBytes, 128);
  }
  const LsBuffer cullTable =
      cullBytes ? ls.allocate("field cull table", cullBytes, 128) : LsBuffer{};
  const LsBuffer inputLists =
      ls.allocate("input DMA lists", inputListElements * sizeof(DmaListElement), 16);
  ls.allocate("depth (next tile)", inputBytes, 128);
  if (prefetchNormals) {
    ls.allocate("normals (next tile)", inputBytes, 128);
    ls.allocate("receiver classes (next tile)", classBytes, 128);
  }
  if (cullBytes) ls.allocate("field cull table (next tile)", cullBytes, 128);
  ls.allocate("input DMA lists (next tile)", inputListElements * sizeof(DmaListElement), 16);
  const LsBuffer acc = ls.allocate("AO product", (g.height + g.spareRows) * g.accStride, 128);
  const LsBuffer aoBytes = ls.allocate("AO bytes", (g.height + g.spareRows) * g.aoStride, 128);
  ls.allocate("AO bytes (previous tile, in flight)", g.height * g.aoStride, 128);

  // One list element per row of a G-buffer plane.
  auto appendRows = [&](std::vector<DmaListElement>& list, Ea plane, std::uint32_t pitch,
                        std::uint32_t rowBytes, std::uint32_t firstByte) {
    for (std::uint32_t r = 0; r < g.height; ++r)
      list.push_back({rowBytes, lowWord(plane + Ea{g.y0 + r} * pitch + firstByte)});
  };
  auto appendNormalAndClassRows = [&](std::vector<DmaListElement>& list) {
    appendRows(list, frame.normalEa, frame.normalPitch, g.inputStride, g.x0 * 4);
    appendRows(list, frame.classEa, frame.classPitch, g.classStride, g.x0 * 2 - g.classLead);
  };
  auto getNormalsAndClasses = [&](std::span<const DmaListElement> lists, std::uint32_t tag) {
    mfc.getl(normals, 0, highWord(frame.normalEa), lists.subspan(0, g.height), tag, "normals");
    mfc.getl(classes, 0, highWord(frame.classEa), lists.subspan(g.height, g.height), tag,
             "receiver classes");
  };

  // ---- prefetchable input: depth (and normals, classes) a row per list element; the cull table
  {
    std::vector<DmaListElement> lists;
    appendRows(lists, frame.depthEa, frame.depthPitch, g.inputStride, g.x0 * 4);
    if (prefetchNormals) appendNormalAndClassRows(lists);
    if (cullBytes) appendChunks(lists, frame.cullTableEa, cullBytes);
    const std::span<const DmaListElement> all = placeList(ls, inputLists, 0, lists);
    const std::uint32_t planes = prefetchNormals ? 3 : 1;
    Mfc::PrefetchableInput prefetch(mfc);
    mfc.getl(depth, 0, highWord(frame.depthEa), all.subspan(0, g.height), kTagInputs, "depth");
    if (prefetchNormals) getNormalsAndClasses(all.subspan(g.height, 2 * g.height), kTagInputs);
    if (cullBytes)
      mfc.getl(cullTable, 0, highWord(frame.cullTableEa), all.subspan(planes * g.height),
               kTagInputs, "field cull table");
  }
  mfc.waitTags(1u << kTagInputs);

  TileView view;
  view.depth = ls.span<const std::byte>(depth);
  view.acc = ls.span<std::byte>(acc);
  view.ao = ls.span<std::byte>(aoBytes);
  view.rows = g.height;
  view.iterations = g.iterations;
  view.inputStride = g.inputStride;
  view.idStride = g.classStride;
  view.idLead = g.classLead;
  view.accStride = g.accStride;
  view.aoStride = g.aoStride;
  view.aoLead = g.aoLead;
  view.aoQuadwords = g.aoQuadwords;
  view.x0 = static_cast<float>(g.x0);
  view.y0 = static_cast<float>(g.y0);
  view.rayScaleX = frame.rayScaleX;
  view.rayBiasX = frame.rayBiasX;
  view.rayScaleY = frame.rayScaleY;
  view.rayBiasY = frame.rayBiasY;

  DepthBounds bounds;
  segment(
      "depth bounds", [&] { bounds = depthBoundsPass(m, view); },
      [&](const KernelCosts& k) {
        return k.depthBounds.cycles(g.height, g.iterations) + (bounds.any ? 0 : k.emptyTile);
      });
  summary.empty = !bounds.any;

  // ---- cull: the screen rectangle, then the tile's frustum and depth range ----------------
  std::vector<Survivor> survivors;
  if (bounds.any && frame.fieldCount > 0) {
    summary.fieldsTested = frame.fieldCount;
    const TileFrustum frustum = tileFrustum(frame, g, bounds);
    const std::span<const FieldCullRecord> table = ls.span<const FieldCullRecord>(cullTable);
    const std::span<const std::byte> tableBytes = ls.span<const std::byte>(cullTable);
    CullTally tally;
    segment(
        "cull " + std::to_string(frame.fieldCount) + " fields",
        [&] {
          for (std::uint32_t e = 0; e < frame.fieldCount; ++e) {
            const PassRange range = passRange(table[e], g);
            const Cull c = tally.add(cullEntry(
                m, range.rows() == 0,
                tableBytes.subspan(e * sizeof(FieldCullRecord), sizeof(FieldCullRecord)), frustum));
            if (c == Cull::Hit)
              survivors.push_back({e, range, {}, table[e].textureEa, table[e].textureBytes});
          }
        },
        [&](const KernelCosts& k) { return k.tileCull.cycles(tally); });
  }
  summary.fieldsSurvived = static_cast<std::uint32_t>(survivors.size());

  // ---- cull the survivors again per block (kBlockRows rows by one iteration), against the
  // block's frustum and depth bounds: a field is evaluated only over the blocks it may touch.
  if (!survivors.empty()) {
    const CullTally tally =
        cullPerBlock(m, segment, ls, g, view, ls.span<const std::byte>(cullTable), survivors,
                     "block depth bounds", "fields");
    summary.blocksTested = static_cast<std::uint32_t>(
        tally.count(Cull::Outside) + tally.count(Cull::Missed) + tally.count(Cull::Hit));
    summary.blocksCulled =
        static_cast<std::uint32_t>(tally.count(Cull::Outside) + tally.count(Cull::Missed));
  }

  // ---- AO decals (decal_pass.h), multiplied into the AO product before
  // the fields take what is left of the store for their texture slots.
  const DecalPassSummary decals =
      runDecalPass(machine, mfc, frame,
                   {job, g.x0, g.y0, g.width, g.height, bounds, tileFrustum(frame, g, bounds)},
                   view, costs, [&] {
                     if (!prefetchNormals) {  // fetched on demand: a decal reached the tile
                       normals = ls.allocate("normals", inputBytes, 128);
                       classes = ls.allocate("receiver classes", classBytes, 128);
                       const LsBuffer rowLists = ls.allocate(
                           "decal normal DMA lists", 2 * g.height * sizeof(DmaListElement), 16);
                       std::vector<DmaListElement> list;
                       appendNormalAndClassRows(list);
                       getNormalsAndClasses(placeList(ls, rowLists, 0, list), kTagFieldInputs);
                       mfc.waitTags(1u << kTagFieldInputs);
                     }
                     view.normal = ls.span<const std::byte>(normals);
                     view.ids = ls.span<const std::byte>(classes);
                   });
  summary.decalsSurvived = decals.decalsSurvived;
  summary.decalBlockBytes = decals.blockBytes;
  summary.decalsApplied = decals.decalsApplied;
  summary.decalBlocksFetched = decals.blocksFetched;
  summary.decalTableBytes = decals.tableBytes;
  summary.decalCycles = decals.cycles;
  summary.decalRectanglePixels = decals.rectanglePixels;
  summary.decalPixelsEvaluated = decals.pixelsEvaluated;
  const std::uint32_t decalPeak =
      decals.lsPeak;  // its scratch is freed: the high-water mark keeps it

  // ---- a field survives: the survivors' records (and the normals and classes when they are
  // fetched on demand: a tile with a field then waits for them once, a tile without one
  // never moves them), then the textures.
  if (!survivors.empty()) {
    const std::uint32_t n = static_cast<std::uint32_t>(survivors.size());
    const bool fetchRows = !prefetchNormals && view.normal.empty();  // not yet for a decal
    if (fetchRows) {
      normals = ls.allocate("normals", inputBytes, 128);
      classes = ls.allocate("receiver classes", classBytes, 128);
    }
    const std::uint32_t rowElements = fetchRows ? 2 * g.height : 0;
    const LsBuffer records = ls.allocate("field records", n * sizeof(FieldEvalRecord), 128);
    const LsBuffer fieldLists =
        ls.allocate("field input DMA lists", (rowElements + n) * sizeof(DmaListElement), 16);
    std::vector<DmaListElement> list;
    if (fetchRows) appendNormalAndClassRows(list);
    for (const Survivor& s : survivors)
      list.push_back({static_cast<std::uint32_t>(sizeof(FieldEvalRecord)),
                      lowWord(frame.evalTableEa + Ea{s.entry} * sizeof(FieldEvalRecord))});
    const std::span<const DmaListElement> all = placeList(ls, fieldLists, 0, list);
    if (fetchRows) getNormalsAndClasses(all, kTagFieldInputs);
    mfc.getl(records, 0, highWord(frame.evalTableEa), all.subspan(rowElements), kTagFieldInputs,
             "field records");
    mfc.waitTags(1u << kTagFieldInputs);
    view.normal = ls.span<const std::byte>(normals);
    view.ids = ls.span<const std::byte>(classes);
    const std::span<const FieldEvalRecord> fields = ls.span<const FieldEvalRecord>(records);
    const std::span<const std::byte> recordBytes = ls.span<const std::byte>(records);
    auto recordOf = [&](std::uint32_t s) {
      return recordBytes.subspan(s * sizeof(FieldEvalRecord), sizeof(FieldEvalRecord));
    };

    const LsBuffer textureLists[2] = {
        ls.allocate("texture DMA list A", kMaxTextureListElements * sizeof(DmaListElement), 16),
        ls.allocate("texture DMA list B", kMaxTextureListElements * sizeof(DmaListElement), 16)};
    const std::uint32_t free = ls.capacity() - ls.used();
    const std::uint32_t slotBudget = free > 256 ? (free - 256) / 256 * 128 : 0;

    std::vector<Piece> pieces;
    for (std::uint32_t s = 0; s < n; ++s) {
      const FieldEvalRecord& field = fields[s];
      const std::string name = fieldName(fieldNames, survivors[s].entry);
      if (roundUp(field.textureBytes, 128) <= slotBudget) {
        TextureWindow whole;
        whole.y1 = whole.ownY1 = field.res[1] - 1;
        whole.z1 = whole.ownZ1 = field.res[2] - 1;
        whole.sliceBytes = field.slicePitch;
        pieces.push_back({s, whole, true});
        continue;
      }
      ++summary.fieldsStreamed;
      TouchedVoxels touched;
      segment(
          name + ": touched voxels",
          [&] {
            touched = touchedVoxelsPass(m, view, recordOf(s), survivors[s].range, frame.settings);
          },
          [&](const KernelCosts& k) {
            return k.touchedVoxels.cycles(survivors[s].range.rows(),
                                          survivors[s].range.iterations()) +
                   (touched.any ? 0 : k.untouchedField);
          });
      if (!touched.any) continue;  // no receiver of this tile inside the box: nothing to fetch
      for (const TextureWindow& w : planTextureWindows(field, touched, slotBudget, name))
        pieces.push_back({s, w, false});
    }

    if (!pieces.empty()) {
      std::uint32_t slotBytes = 0;
      for (const Piece& p : pieces) slotBytes = std::max(slotBytes, roundUp(p.window.bytes(), 128));
      LsBuffer slots[2];
      slots[0] = ls.allocate("texture slot A", slotBytes, 128);
      if (pieces.size() > 1) slots[1] = ls.allocate("texture slot B", slotBytes, 128);
      auto label = [&](const Piece& p) {
        std::string text = fieldName(fieldNames, survivors[p.survivor].entry);
        if (!p.whole)
          text += " z " + std::to_string(p.window.z0) + "-" + std::to_string(p.window.z1) + " y " +
                  std::to_string(p.window.y0) + "-" + std::to_string(p.window.y1);
        return text;
      };
      auto issue = [&](std::size_t i) {
        const Piece& p = pieces[i];
        const Survivor& s = survivors[p.survivor];
        const std::vector<DmaListElement> elements =
            textureWindowElements(fields[p.survivor], p.window, s.textureEa);
        mfc.getl(slots[i % 2], 0, highWord(s.textureEa),
                 placeList(ls, textureLists[i % 2], 0, elements), kTagTexture + i % 2,
                 label(p) + " texture");
        summary.textureBytes += p.window.bytes();
      };
      issue(0);
      if (pieces.size() > 1) issue(1);
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        const Piece& p = pieces[i];
        mfc.waitTags(1u << (kTagTexture + i % 2));
        const std::span<const std::byte> texture =
            ls.span<const std::byte>(slots[i % 2]).first(p.window.bytes());
        const std::vector<PassRange>& blocks = survivors[p.survivor].blocks;
        segment(
            label(p) + ": evaluate",
            [&] {
              evaluateFieldPass(m, view, recordOf(p.survivor), texture, p.window, blocks,
                                frame.settings);
            },
            [&](const KernelCosts& k) { return k.evaluateCycles(blocks); });
        for (const PassRange& b : blocks)
          summary.pixelFieldsEvaluated +=
              std::uint64_t{b.rows()} * b.iterations() * kIterationPixels;
        if (i + 2 < pieces.size()) issue(i + 2);
      }
      summary.texturePieces = static_cast<std::uint32_t>(pieces.size());
    }
  }

  if (summary.texturePieces > 0 || decals.decalsApplied > 0) {
    segment(
        "pack AO bytes", [&] { packPass(m, view); },
        [&](const KernelCosts& k) {
          return k.pack.cycles(ceilDiv(g.height, kUnroll), g.aoQuadwords);
        });
  } else {
    segment(
        "fill AO bytes", [&] { fillPass(m, view); },
        [&](const KernelCosts& k) {
          return k.fill.cycles(ceilDiv(g.height, kUnroll), g.aoQuadwords);
        });
  }

  putAoBytes(mfc, frame, g, aoBytes);
  summary.lsHighWater = std::max(ls.used(), decalPeak);
  return summary;
}

template TileJobSummary runTileJob<NativeMachine>(NativeMachine&, Mfc&, const FrameLayout&,
                                                  std::uint32_t, const KernelCosts*,
                                                  std::span<const std::string>);
template TileJobSummary runTileJob<CountingMachine>(CountingMachine&, Mfc&, const FrameLayout&,
                                                    std::uint32_t, const KernelCosts*,
                                                    std::span<const std::string>);

}  // namespace aof::spu
