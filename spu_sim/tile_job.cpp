#include "spu_sim/tile_job.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "spu_sim/block_cull.h"
#include "spu_sim/compute_segment.h"
#include "spu_sim/decal_pass.h"
#include "spu_sim/dma_list.h"

namespace aof::spu {
namespace {

// Tags of the two G-buffer input sets, of the two AO-byte buffers, and of the texture slots.
constexpr std::uint32_t kTagInputs[2] = {0, 6};
constexpr std::uint32_t kTagFieldInputs = 1;  // normals, classes, records
constexpr std::uint32_t kTagTexture = 2;      // and 3: the two texture slots
constexpr std::uint32_t kTagOutput[2] = {4, 5};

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

std::string fieldName(std::span<const std::string> names, std::uint32_t entry) {
  return entry < names.size() ? names[entry] : "field " + std::to_string(entry);
}

// The AO bytes out, left in flight: the next tile does not wait for them. A row that is not
// whole quadwords cannot follow the previous one in a single list (LS and EA must agree mod
// 16 element by element): then each row is its own list.
bool aoRowsInOneList(const TileGeometry& g) {
  return g.aoLead == 0 && g.width % 16 == 0;
}

std::vector<DmaListElement> aoRowPieces(const FrameLayout& frame, const TileGeometry& g,
                                        std::uint32_t r) {
  std::vector<DmaListElement> row;
  appendAlignedPieces(row, frame.aoEa + Ea{g.y0 + r} * frame.aoPitch + g.x0, g.width);
  return row;
}

std::uint32_t aoListElements(const FrameLayout& frame, const TileGeometry& g) {
  return aoRowsInOneList(g)
             ? g.height
             : g.height * static_cast<std::uint32_t>(aoRowPieces(frame, g, 0).size());
}

void putAoBytes(Mfc& mfc, const FrameLayout& frame, const TileGeometry& g, const LsBuffer& aoBytes,
                const LsBuffer& aoList, std::uint32_t tag) {
  LocalStore& ls = mfc.localStore();
  const Ea aoRow0 = frame.aoEa + Ea{g.y0} * frame.aoPitch + g.x0;
  if (aoRowsInOneList(g)) {
    std::vector<DmaListElement> list;
    for (std::uint32_t r = 0; r < g.height; ++r)
      list.push_back({g.width, lowWord(aoRow0 + Ea{r} * frame.aoPitch)});
    mfc.putl(aoBytes, 0, highWord(aoRow0), placeList(ls, aoList, 0, list), tag, "AO bytes");
  } else {
    for (std::uint32_t r = 0; r < g.height; ++r) {
      const std::vector<DmaListElement> row = aoRowPieces(frame, g, r);
      mfc.putl(aoBytes, r * g.aoStride + g.aoLead, highWord(aoRow0),
               placeList(ls, aoList, r * static_cast<std::uint32_t>(row.size()), row), tag,
               "AO bytes row " + std::to_string(r));
    }
  }
}

}  // namespace

namespace {

// The buffers of one tile's G-buffer input. A job has two sets: the tile it works on, and its
// next tile's, arriving meanwhile (for the job's last tile, the next job's first).
struct InputSet {
  LsBuffer depth, normals, classes, lists;
};

// A field's record or whole texture kept in the top of the local store for the job's later
// tiles (LocalStore::allocateTop).
struct Resident {
  LsBuffer buffer;
  std::uint32_t offset = 0;  // of a record in its buffer
};

template <SpuMachine B>
class JobProgram {
 public:
  JobProgram(B& machine, Mfc& mfc, const FrameLayout& frame, std::uint32_t job,
             const KernelCosts* costs, std::span<const std::string> fieldNames)
      : machine_(machine),
        m_(machine),
        segment_(machine, mfc, costs),
        mfc_(mfc),
        ls_(mfc.localStore()),
        frame_(frame),
        costs_(costs),
        fieldNames_(fieldNames),
        tiles_(frame.tilesOfJob(job)),
        records_(frame.fieldCount),
        textures_(frame.fieldCount) {}

  TileJobSummary run();

 private:
  bool needsInput(std::uint32_t tile) const {
    return frame_.tileCandidates.empty() || frame_.tileCandidates[tile] ||
           frame_.decals.reaches(tile);
  }
  void allocateJobBuffers();
  void getInput(const TileGeometry& g, const InputSet& set, std::uint32_t tag, bool prefetchable);
  // laterInput: a later tile of the job fetches its G-buffer (and may use what this one keeps).
  void runTile(std::size_t t, const InputSet& set, std::uint32_t inputTag, bool laterInput);
  void fieldsOfTile(const TileGeometry& g, TileView& view, std::vector<Survivor>& survivors,
                    bool laterInput);
  void putTile(const TileGeometry& g, TileView& view, std::size_t t, bool evaluated);
  std::span<const DmaListElement> getNormalsOnDemand(const TileGeometry& g, TileView& view,
                                                     std::span<const DmaListElement> more,
                                                     const char* listName);

  B& machine_;
  Unrolled<B, kUnroll> m_;
  Segments<B> segment_;
  Mfc& mfc_;
  LocalStore& ls_;
  const FrameLayout& frame_;
  const KernelCosts* costs_;
  std::span<const std::string> fieldNames_;
  std::vector<std::uint32_t> tiles_;
  TileJobSummary summary_;

  // Job-level buffers: the input sets sized for the frame's largest tile (one of them takes
  // the next job's input), the AO product and bytes for the job's own tiles.
  InputSet inputs_[2];
  LsBuffer cullTable_, acc_, aoBytes_[2], aoLists_[2];
  std::uint32_t inputBytes_ = 0, classBytes_ = 0, cullBytes_ = 0;
  // Per table entry: its record and whole texture, once a tile of the job fetched them.
  std::vector<std::optional<Resident>> records_, textures_;
  // Kept for later tiles: records always, whole textures while the budget lasts.
  std::uint32_t residentBudget_ = 0, residentBytes_ = 0;
};

template <SpuMachine B>
void JobProgram<B>::allocateJobBuffers() {
  std::uint32_t aoRows = 0, aoStride = 0, accBytes = 0, aoElements = 0;
  bool anyInput = false;
  for (std::uint32_t tile : tiles_) {
    const TileGeometry g = tileGeometry(frame_, tile);
    aoRows = std::max(aoRows, g.height + g.spareRows);
    aoStride = std::max(aoStride, g.aoStride);
    accBytes = std::max(accBytes, (g.height + g.spareRows) * g.accStride);
    aoElements = std::max(aoElements, aoListElements(frame_, g));
    anyInput = anyInput || needsInput(tile);
  }
  const TileBuffers& all = frame_.largestTile;
  if (all.height == 0)
    throw std::logic_error("runTileJob: FrameLayout::largestTile not set (largestTileBuffers)");
  if (anyInput) {
    // Both sets are sized for any tile of the frame: one of them takes the next job's input.
    const bool prefetchNormals = frame_.prefetchNormals;
    inputBytes_ = all.height * all.inputStride;
    classBytes_ = all.height * all.classStride;
    cullBytes_ = frame_.fieldCount * static_cast<std::uint32_t>(sizeof(FieldCullRecord));
    const std::uint32_t listElements =
        (prefetchNormals ? 3 : 1) * all.height + ceilDiv(cullBytes_, kMaxDmaTransferBytes);
    for (int i = 0; i < 2; ++i) {
      const std::string next = i == 0 ? "" : " (next tile)";
      InputSet& set = inputs_[i];
      set.depth = ls_.allocate("depth" + next, inputBytes_, 128);
      if (prefetchNormals) {
        set.normals = ls_.allocate("normals" + next, inputBytes_, 128);
        set.classes = ls_.allocate("receiver classes" + next, classBytes_, 128);
      }
      if (cullBytes_) {
        const LsBuffer table = ls_.allocate("field cull table" + next, cullBytes_, 128);
        if (i == 0) cullTable_ = table;  // the other one is the next job's
      }
      set.lists = ls_.allocate("input DMA lists" + next, listElements * sizeof(DmaListElement), 16);
    }
    acc_ = ls_.allocate("AO product", accBytes, 128);
  }
  // This job's tiles pack into one AO buffer, or two in turn; the previous job's last tile's
  // bytes and list may still be in flight in one more.
  const int own = tiles_.size() > 1 ? 2 : 1;
  for (int i = 0; i < own; ++i) {
    const std::string which = i == 0 ? "" : " (alternate tile)";
    aoBytes_[i] = ls_.allocate("AO bytes" + which, aoRows * aoStride, 128);
    aoLists_[i] = ls_.allocate("AO DMA list" + which, aoElements * sizeof(DmaListElement), 16);
  }
  ls_.allocate("AO bytes (previous tile, in flight)", all.height * all.aoStride, 128);
  ls_.allocate("AO DMA list (previous tile, in flight)", all.aoElements * sizeof(DmaListElement),
               16);
  // Records and whole textures may stay for the job's later tiles in a quarter of what is
  // left; the rest stays for each tile's scratch and texture slots.
  if (tiles_.size() > 1) residentBudget_ = (ls_.capacity() - ls_.used()) / 4 / 128 * 128;
}

// The tile's depth (and normals and classes, when prefetched) a row per list element; with
// the job's first input, the field cull table.
template <SpuMachine B>
void JobProgram<B>::getInput(const TileGeometry& g, const InputSet& set, std::uint32_t tag,
                             bool prefetchable) {
  const bool withNormals = frame_.prefetchNormals;
  const bool withTable = prefetchable && cullBytes_ > 0;
  std::vector<DmaListElement> lists;
  auto appendRows = [&](Ea plane, std::uint32_t pitch, std::uint32_t rowBytes,
                        std::uint32_t firstByte) {
    for (std::uint32_t r = 0; r < g.height; ++r)
      lists.push_back({rowBytes, lowWord(plane + Ea{g.y0 + r} * pitch + firstByte)});
  };
  appendRows(frame_.depthEa, frame_.depthPitch, g.inputStride, g.x0 * 4);
  if (withNormals) {
    appendRows(frame_.normalEa, frame_.normalPitch, g.inputStride, g.x0 * 4);
    appendRows(frame_.classEa, frame_.classPitch, g.classStride, g.x0 * 2 - g.classLead);
  }
  if (withTable) appendChunks(lists, frame_.cullTableEa, cullBytes_);
  const std::span<const DmaListElement> all = placeList(ls_, set.lists, 0, lists);
  std::optional<Mfc::PrefetchableInput> scope;
  if (prefetchable) scope.emplace(mfc_);
  mfc_.getl(set.depth, 0, highWord(frame_.depthEa), all.subspan(0, g.height), tag, "depth");
  if (withNormals) {
    mfc_.getl(set.normals, 0, highWord(frame_.normalEa), all.subspan(g.height, g.height), tag,
              "normals");
    mfc_.getl(set.classes, 0, highWord(frame_.classEa), all.subspan(2 * g.height, g.height), tag,
              "receiver classes");
  }
  if (withTable)
    mfc_.getl(cullTable_, 0, highWord(frame_.cullTableEa),
              all.subspan((withNormals ? 3 : 1) * g.height), tag, "field cull table");
}

template <SpuMachine B>
TileJobSummary JobProgram<B>::run() {
  {
    const TileGeometry first = tileGeometry(frame_, tiles_.front());
    const TileGeometry last = tileGeometry(frame_, tiles_.back());
    summary_.x0 = first.x0;
    summary_.y0 = first.y0;
    summary_.width = last.x0 + last.width - first.x0;
    summary_.height = last.y0 + last.height - first.y0;
    summary_.tiles = static_cast<std::uint32_t>(tiles_.size());
  }
  allocateJobBuffers();

  // Tiles that need their G-buffer take the two input sets in turn. The first one's input
  // (and the cull table) is the job's prefetchable input; each later one is fetched while the
  // one before it computes; when the last one begins, the other set is free for the next job.
  std::vector<std::size_t> inputTiles;
  for (std::size_t t = 0; t < tiles_.size(); ++t)
    if (needsInput(tiles_[t])) inputTiles.push_back(t);
  if (!inputTiles.empty())
    getInput(tileGeometry(frame_, tiles_[inputTiles[0]]), inputs_[0], kTagInputs[0], true);

  for (std::size_t t = 0, k = 0; t < tiles_.size(); ++t) {
    const std::uint32_t mark = ls_.mark();
    if (t >= 2) mfc_.waitTags(1u << kTagOutput[t % 2]);  // the AO bytes of tile t - 2 are out
    if (k < inputTiles.size() && inputTiles[k] == t) {
      if (k + 1 < inputTiles.size()) {
        getInput(tileGeometry(frame_, tiles_[inputTiles[k + 1]]), inputs_[(k + 1) % 2],
                 kTagInputs[(k + 1) % 2], false);
      } else {
        mfc_.markNextJobPrefetch();
      }
      runTile(t, inputs_[k % 2], kTagInputs[k % 2], k + 1 < inputTiles.size());
      ++k;
    } else {
      // No field's or decal's screen rectangle reaches the tile (the PPU's binning, a flag in
      // the job's parameters): nothing to fetch, cull or evaluate, and every AO byte is 255.
      const TileGeometry g = tileGeometry(frame_, tiles_[t]);
      TileView view;
      view.ao = ls_.span<std::byte>(aoBytes_[t % 2]);
      view.rows = g.height;
      view.aoStride = g.aoStride;
      view.aoQuadwords = g.aoQuadwords;
      putTile(g, view, t, false);
    }
    ls_.release(mark);
  }
  // Only the last tile's AO bytes stay in flight into the next job.
  if (tiles_.size() >= 2) mfc_.waitTags(1u << kTagOutput[tiles_.size() % 2]);
  summary_.noCandidates = inputTiles.empty();
  summary_.empty = !inputTiles.empty() && summary_.emptyTiles == inputTiles.size();
  summary_.lsHighWater = ls_.jobHighWater();
  return summary_;
}

template <SpuMachine B>
void JobProgram<B>::putTile(const TileGeometry& g, TileView& view, std::size_t t, bool evaluated) {
  if (evaluated) {
    segment_(
        "pack AO bytes", [&] { packPass(m_, view); },
        [&](const KernelCosts& k) {
          return k.pack.cycles(ceilDiv(g.height, kUnroll), g.aoQuadwords);
        });
  } else {
    segment_(
        "fill AO bytes", [&] { fillPass(m_, view); },
        [&](const KernelCosts& k) {
          return k.fill.cycles(ceilDiv(g.height, kUnroll), g.aoQuadwords);
        });
  }
  putAoBytes(mfc_, frame_, g, aoBytes_[t % 2], aoLists_[t % 2], kTagOutput[t % 2]);
}

template <SpuMachine B>
void JobProgram<B>::runTile(std::size_t t, const InputSet& set, std::uint32_t inputTag,
                            bool laterInput) {
  const std::uint32_t tile = tiles_[t];
  const TileGeometry g = tileGeometry(frame_, tile);
  const bool prefetchNormals = frame_.prefetchNormals;
  mfc_.waitTags(1u << inputTag);

  TileView view;
  view.depth = ls_.span<const std::byte>(set.depth).first(g.height * g.inputStride);
  if (prefetchNormals) {
    view.normal = ls_.span<const std::byte>(set.normals).first(g.height * g.inputStride);
    view.ids = ls_.span<const std::byte>(set.classes).first(g.height * g.classStride);
  }
  view.acc = ls_.span<std::byte>(acc_).first((g.height + g.spareRows) * g.accStride);
  view.ao = ls_.span<std::byte>(aoBytes_[t % 2]).first((g.height + g.spareRows) * g.aoStride);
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
  view.rayScaleX = frame_.rayScaleX;
  view.rayBiasX = frame_.rayBiasX;
  view.rayScaleY = frame_.rayScaleY;
  view.rayBiasY = frame_.rayBiasY;

  DepthBounds bounds;
  segment_(
      "depth bounds", [&] { bounds = depthBoundsPass(m_, view); },
      [&](const KernelCosts& k) {
        return k.depthBounds.cycles(g.height, g.iterations) + (bounds.any ? 0 : k.emptyTile);
      });
  if (!bounds.any) ++summary_.emptyTiles;

  // ---- cull: the screen rectangle, then the tile's frustum and depth range ----------------
  std::vector<Survivor> survivors;
  if (bounds.any && frame_.fieldCount > 0) {
    summary_.fieldsTested += frame_.fieldCount;
    const TileFrustum frustum = tileFrustum(frame_, g, bounds);
    const std::span<const FieldCullRecord> table = ls_.span<const FieldCullRecord>(cullTable_);
    const std::span<const std::byte> tableBytes = ls_.span<const std::byte>(cullTable_);
    CullTally tally;
    segment_(
        "cull " + std::to_string(frame_.fieldCount) + " fields",
        [&] {
          for (std::uint32_t e = 0; e < frame_.fieldCount; ++e) {
            const PassRange range = passRange(table[e], g);
            const Cull c = tally.add(cullEntry(
                m_, range.rows() == 0,
                tableBytes.subspan(e * sizeof(FieldCullRecord), sizeof(FieldCullRecord)), frustum));
            if (c == Cull::Hit)
              survivors.push_back({e, range, {}, table[e].textureEa, table[e].textureBytes});
          }
        },
        [&](const KernelCosts& k) { return k.tileCull.cycles(tally); });
  }
  summary_.fieldsSurvived += static_cast<std::uint32_t>(survivors.size());

  // ---- cull the survivors again per block (kBlockRows rows by one iteration), against the
  // block's frustum and depth bounds: a field is evaluated only over the blocks it may touch.
  if (!survivors.empty()) {
    const CullTally tally =
        cullPerBlock(m_, segment_, ls_, g, view, ls_.span<const std::byte>(cullTable_), survivors,
                     "block depth bounds", "fields");
    summary_.blocksTested += static_cast<std::uint32_t>(
        tally.count(Cull::Outside) + tally.count(Cull::Missed) + tally.count(Cull::Hit));
    summary_.blocksCulled +=
        static_cast<std::uint32_t>(tally.count(Cull::Outside) + tally.count(Cull::Missed));
  }

  // ---- AO decals (decal_pass.h), multiplied into the AO product before the fields take what
  // is left of the store for their texture slots.
  const DecalPassSummary decals =
      runDecalPass(machine_, mfc_, frame_,
                   {tile, g.x0, g.y0, g.width, g.height, bounds, tileFrustum(frame_, g, bounds)},
                   view, costs_, [&] {
                     if (!prefetchNormals) {  // fetched on demand: a decal reached the tile
                       getNormalsOnDemand(g, view, {}, "decal normal DMA lists");
                       mfc_.waitTags(1u << kTagFieldInputs);
                     }
                   });
  summary_.decalsSurvived += decals.decalsSurvived;
  summary_.decalBlockBytes += decals.blockBytes;
  summary_.decalsApplied += decals.decalsApplied;
  summary_.tilesWithDecals += decals.decalsApplied > 0;
  summary_.decalBlocksFetched += decals.blocksFetched;
  summary_.decalTableBytes += decals.tableBytes;
  summary_.decalCycles += decals.cycles;
  summary_.decalRectanglePixels += decals.rectanglePixels;
  summary_.decalPixelsEvaluated += decals.pixelsEvaluated;

  const std::uint32_t piecesBefore = summary_.texturePieces;
  if (!survivors.empty()) fieldsOfTile(g, view, survivors, laterInput);
  const bool fieldsEvaluated = summary_.texturePieces > piecesBefore;
  summary_.tilesWithFields += fieldsEvaluated;
  putTile(g, view, t, fieldsEvaluated || decals.decalsApplied > 0);
}

// The tile's normals and classes, fetched only now that a field or decal needs them (with
// --normals-on-demand), on tag kTagFieldInputs; `more` elements follow them in the same list
// buffer, placed in the local store, and are returned for the caller's own command.
template <SpuMachine B>
std::span<const DmaListElement> JobProgram<B>::getNormalsOnDemand(
    const TileGeometry& g, TileView& view, std::span<const DmaListElement> more,
    const char* listName) {
  const LsBuffer normals = ls_.allocate("normals", inputBytes_, 128);
  const LsBuffer classes = ls_.allocate("receiver classes", classBytes_, 128);
  const LsBuffer lists =
      ls_.allocate(listName, (2 * g.height + more.size()) * sizeof(DmaListElement), 16);
  std::vector<DmaListElement> list;
  for (std::uint32_t r = 0; r < g.height; ++r)
    list.push_back(
        {g.inputStride, lowWord(frame_.normalEa + Ea{g.y0 + r} * frame_.normalPitch + g.x0 * 4)});
  for (std::uint32_t r = 0; r < g.height; ++r)
    list.push_back({g.classStride, lowWord(frame_.classEa + Ea{g.y0 + r} * frame_.classPitch +
                                           g.x0 * 2 - g.classLead)});
  list.insert(list.end(), more.begin(), more.end());
  const std::span<const DmaListElement> all = placeList(ls_, lists, 0, list);
  mfc_.getl(normals, 0, highWord(frame_.normalEa), all.subspan(0, g.height), kTagFieldInputs,
            "normals");
  mfc_.getl(classes, 0, highWord(frame_.classEa), all.subspan(g.height, g.height), kTagFieldInputs,
            "receiver classes");
  view.normal = ls_.span<const std::byte>(normals).first(g.height * g.inputStride);
  view.ids = ls_.span<const std::byte>(classes).first(g.height * g.classStride);
  return all.subspan(2 * g.height);
}

// The survivors' records (and the normals and classes when they are fetched on demand: a
// tile with a field then waits for them once, a tile without one never moves them), then the
// textures. What an earlier tile of the job fetched is still there: its records and whole
// textures stay in the top of the store, a whole texture while the resident budget lasts.
template <SpuMachine B>
void JobProgram<B>::fieldsOfTile(const TileGeometry& g, TileView& view,
                                 std::vector<Survivor>& survivors, bool laterInput) {
  const std::uint32_t n = static_cast<std::uint32_t>(survivors.size());
  std::vector<DmaListElement> recordList;
  for (const Survivor& s : survivors) {
    if (records_[s.entry]) {
      ++summary_.recordsReused;
      continue;
    }
    recordList.push_back({static_cast<std::uint32_t>(sizeof(FieldEvalRecord)),
                          lowWord(frame_.evalTableEa + Ea{s.entry} * sizeof(FieldEvalRecord))});
  }
  // The new records stay for later tiles (top of the store) while the resident budget lasts;
  // past it they are this tile's scratch, as in a one-tile job.
  std::vector<std::optional<Resident>> tileRecords(n);
  const bool fetchRows = !frame_.prefetchNormals && view.normal.empty();  // not yet for a decal
  if (fetchRows || !recordList.empty()) {
    LsBuffer records;
    if (!recordList.empty()) {
      const std::uint32_t bytes =
          static_cast<std::uint32_t>(recordList.size() * sizeof(FieldEvalRecord));
      const bool keep = laterInput && residentBytes_ + roundUp(bytes, 128) <= residentBudget_;
      records = keep ? ls_.allocateTop("field records", bytes, 128)
                     : ls_.allocate("field records", bytes, 128);
      if (keep) residentBytes_ += roundUp(bytes, 128);
      std::uint32_t offset = 0;
      for (std::uint32_t i = 0; i < n; ++i) {
        if (records_[survivors[i].entry]) continue;
        tileRecords[i] = Resident{records, offset};
        if (keep) records_[survivors[i].entry] = tileRecords[i];
        offset += sizeof(FieldEvalRecord);
      }
    }
    std::span<const DmaListElement> placed;
    if (fetchRows) {
      placed = getNormalsOnDemand(g, view, recordList, "field input DMA lists");
    } else {
      const LsBuffer lists =
          ls_.allocate("field input DMA lists", recordList.size() * sizeof(DmaListElement), 16);
      placed = placeList(ls_, lists, 0, recordList);
    }
    if (!recordList.empty())
      mfc_.getl(records, 0, highWord(frame_.evalTableEa), placed, kTagFieldInputs, "field records");
    mfc_.waitTags(1u << kTagFieldInputs);
  }
  for (std::uint32_t i = 0; i < n; ++i)
    if (!tileRecords[i]) tileRecords[i] = records_[survivors[i].entry];
  auto recordOf = [&](std::uint32_t s) {
    const Resident& r = *tileRecords[s];
    return ls_.span<const std::byte>(r.buffer).subspan(r.offset, sizeof(FieldEvalRecord));
  };
  std::vector<FieldEvalRecord> fields(n);  // the records as the job's code reads them
  for (std::uint32_t i = 0; i < n; ++i)
    std::memcpy(&fields[i], recordOf(i).data(), sizeof(FieldEvalRecord));

  const LsBuffer textureLists[2] = {
      ls_.allocate("texture DMA list A", kMaxTextureListElements * sizeof(DmaListElement), 16),
      ls_.allocate("texture DMA list B", kMaxTextureListElements * sizeof(DmaListElement), 16)};

  // Whole textures for the job's later tiles: kept, or fetched now into the top of the store.
  struct Piece {
    std::uint32_t survivor;
    TextureWindow window;
    bool whole;
    std::optional<LsBuffer> resident;  // else a slot
    bool fetch;
  };
  std::vector<std::optional<LsBuffer>> residentNow(n);
  std::vector<bool> fetchResident(n, false);
  for (std::uint32_t s = 0; s < n; ++s) {
    const std::uint32_t entry = survivors[s].entry;
    if (textures_[entry]) {
      residentNow[s] = textures_[entry]->buffer;
      continue;
    }
    const std::uint32_t bytes = roundUp(survivors[s].textureBytes, 128);
    if (!laterInput || residentBytes_ + bytes > residentBudget_ ||
        bytes > (ls_.capacity() - ls_.used()) / 2)
      continue;
    textures_[entry] = Resident{ls_.allocateTop("texture " + fieldName(fieldNames_, entry),
                                                survivors[s].textureBytes, 128)};
    residentBytes_ += bytes;
    residentNow[s] = textures_[entry]->buffer;
    fetchResident[s] = true;
  }

  const std::uint32_t free = ls_.capacity() - ls_.used();
  const std::uint32_t slotBudget = free > 256 ? (free - 256) / 256 * 128 : 0;
  std::vector<Piece> pieces;
  for (std::uint32_t s = 0; s < n; ++s) {
    const FieldEvalRecord& field = fields[s];
    const std::string name = fieldName(fieldNames_, survivors[s].entry);
    TextureWindow whole;
    whole.y1 = whole.ownY1 = field.res[1] - 1;
    whole.z1 = whole.ownZ1 = field.res[2] - 1;
    whole.sliceBytes = field.slicePitch;
    if (residentNow[s]) {
      pieces.push_back({s, whole, true, residentNow[s], fetchResident[s]});
      continue;
    }
    if (roundUp(field.textureBytes, 128) <= slotBudget) {
      pieces.push_back({s, whole, true, std::nullopt, true});
      continue;
    }
    ++summary_.fieldsStreamed;
    TouchedVoxels touched;
    segment_(
        name + ": touched voxels",
        [&] {
          touched = touchedVoxelsPass(m_, view, recordOf(s), survivors[s].range, frame_.settings);
        },
        [&](const KernelCosts& k) {
          return k.touchedVoxels.cycles(survivors[s].range.rows(),
                                        survivors[s].range.iterations()) +
                 (touched.any ? 0 : k.untouchedField);
        });
    if (!touched.any) continue;  // no receiver of this tile inside the box: nothing to fetch
    for (const TextureWindow& w : planTextureWindows(field, touched, slotBudget, name))
      pieces.push_back({s, w, false, std::nullopt, true});
  }
  if (pieces.empty()) return;

  std::uint32_t slotBytes = 0;
  bool slotUsed[2] = {false, false};
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    if (pieces[i].resident) continue;
    slotBytes = std::max(slotBytes, roundUp(pieces[i].window.bytes(), 128));
    slotUsed[i % 2] = true;
  }
  LsBuffer slots[2];
  if (slotUsed[0]) slots[0] = ls_.allocate("texture slot A", slotBytes, 128);
  if (slotUsed[1]) slots[1] = ls_.allocate("texture slot B", slotBytes, 128);
  auto label = [&](const Piece& p) {
    std::string text = fieldName(fieldNames_, survivors[p.survivor].entry);
    if (!p.whole)
      text += " z " + std::to_string(p.window.z0) + "-" + std::to_string(p.window.z1) + " y " +
              std::to_string(p.window.y0) + "-" + std::to_string(p.window.y1);
    return text;
  };
  auto target = [&](std::size_t i) -> const LsBuffer& {
    return pieces[i].resident ? *pieces[i].resident : slots[i % 2];
  };
  auto issue = [&](std::size_t i) {
    const Piece& p = pieces[i];
    if (!p.fetch) return;
    const Survivor& s = survivors[p.survivor];
    const std::vector<DmaListElement> elements =
        textureWindowElements(fields[p.survivor], p.window, s.textureEa);
    mfc_.getl(target(i), 0, highWord(s.textureEa), placeList(ls_, textureLists[i % 2], 0, elements),
              kTagTexture + i % 2, label(p) + " texture");
    summary_.textureBytes += p.window.bytes();
  };
  issue(0);
  if (pieces.size() > 1) issue(1);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const Piece& p = pieces[i];
    if (p.fetch) {
      mfc_.waitTags(1u << (kTagTexture + i % 2));
    } else {
      ++summary_.texturesReused;
      summary_.textureBytesReused += p.window.bytes();
    }
    const std::span<const std::byte> texture =
        ls_.span<const std::byte>(target(i)).first(p.window.bytes());
    const std::vector<PassRange>& blocks = survivors[p.survivor].blocks;
    segment_(
        label(p) + ": evaluate",
        [&] {
          evaluateFieldPass(m_, view, recordOf(p.survivor), texture, p.window, blocks,
                            frame_.settings);
        },
        [&](const KernelCosts& k) { return k.evaluateCycles(blocks); });
    for (const PassRange& b : blocks)
      summary_.pixelFieldsEvaluated += std::uint64_t{b.rows()} * b.iterations() * kIterationPixels;
    if (i + 2 < pieces.size()) issue(i + 2);
  }
  summary_.texturePieces += static_cast<std::uint32_t>(pieces.size());
}

}  // namespace

TileBuffers largestTileBuffers(const FrameLayout& f) {
  // Widths and AO alignment change along a row, heights down a column.
  TileBuffers b;
  for (std::uint32_t ty = 0; ty < f.tilesY(); ++ty)
    b.height = std::max(b.height, tileGeometry(f, ty * f.tilesX()).height);
  for (std::uint32_t tx = 0; tx < f.tilesX(); ++tx) {
    const TileGeometry g = tileGeometry(f, tx);  // row 0: the full height, if any row has it
    b.inputStride = std::max(b.inputStride, g.inputStride);
    b.classStride = std::max(b.classStride, g.classStride);
    b.aoStride = std::max(b.aoStride, g.aoStride);
    b.aoElements = std::max(b.aoElements, aoListElements(f, g));
  }
  return b;
}

template <SpuMachine B>
TileJobSummary runTileJob(B& machine, Mfc& mfc, const FrameLayout& frame, std::uint32_t job,
                          const KernelCosts* costs, std::span<const std::string> fieldNames) {
  return JobProgram<B>(machine, mfc, frame, job, costs, fieldNames).run();
}

template TileJobSummary runTileJob<NativeMachine>(NativeMachine&, Mfc&, const FrameLayout&,
                                                  std::uint32_t, const KernelCosts*,
                                                  std::span<const std::string>);
template TileJobSummary runTileJob<CountingMachine>(CountingMachine&, Mfc&, const FrameLayout&,
                                                    std::uint32_t, const KernelCosts*,
                                                    std::span<const std::string>);

}  // namespace aof::spu
