#include "spu_sim/spu_engine.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <exception>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "apply/field_eval.h"
#include "spu_sim/dma.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

static_assert(kShortestAxis == apply::kShortestAxis, "the kernel's no-direction bound is apply's");

void validate(const SpuEngineOptions& o) {
  if (o.spus < 1 || o.spus > 64)
    throw std::invalid_argument("--spus must be in 1..64, got " + std::to_string(o.spus));
  if (o.tile < 8 || o.tile > 256 || o.tile % 4 != 0)
    throw std::invalid_argument("--tile must be a multiple of 4 in 8..256, got " +
                                std::to_string(o.tile));
  if (o.jobTilesX < 1 || o.jobTilesX > 16 || o.jobTilesY < 1 || o.jobTilesY > 16)
    throw std::invalid_argument("--job-tiles must be WxH with W and H in 1..16, got " +
                                std::to_string(o.jobTilesX) + "x" + std::to_string(o.jobTilesY));
  if (o.lsKib < 1 || o.lsKib > 65536)
    throw std::invalid_argument("--ls-kib must be in 1..65536, got " + std::to_string(o.lsKib));
  if (o.reserveKib >= o.lsKib)
    throw std::invalid_argument("the code-and-stack reserve (" + std::to_string(o.reserveKib) +
                                " KiB) leaves nothing of --ls-kib " + std::to_string(o.lsKib));
  if (!(o.clockGhz > 0) || o.clockGhz > 100)
    throw std::invalid_argument("the SPU clock must be in (0, 100] GHz");
}

namespace {

// The PPU's estimate of each tile's work: the pixels of the tile that the fields' screen
// rectangles cover (the same rectangles the jobs cull with).
std::vector<std::uint64_t> tileEstimates(const FrameLayout& layout,
                                         std::span<const FieldCullRecord> table) {
  const std::uint32_t tiles = layout.tileCount();
  std::vector<std::uint64_t> estimate(tiles, 0);
  for (std::uint32_t j = 0; j < tiles; ++j) {
    const std::int64_t x0 = std::int64_t{j % layout.tilesX()} * layout.tile;
    const std::int64_t y0 = std::int64_t{j / layout.tilesX()} * layout.tile;
    const std::int64_t x1 = std::min<std::int64_t>(x0 + layout.tile, layout.width);
    const std::int64_t y1 = std::min<std::int64_t>(y0 + layout.tile, layout.height);
    for (const FieldCullRecord& r : table) {
      const std::int64_t w =
          std::min<std::int64_t>(r.screenX1, x1) - std::max<std::int64_t>(r.screenX0, x0);
      const std::int64_t h =
          std::min<std::int64_t>(r.screenY1, y1) - std::max<std::int64_t>(r.screenY0, y0);
      if (w > 0 && h > 0) estimate[j] += static_cast<std::uint64_t>(w * h);
    }
  }
  return estimate;
}

// The job list: one of the heaviest jobs per SPU first (they start at once), then the jobs
// no field reaches (they only put 255s, and their puts overlap the heavy jobs' compute instead
// of crowding the bus at the end), then the rest heaviest first, so that the SPUs finish
// together (longest processing time first).
std::vector<std::uint32_t> jobOrder(const std::vector<std::uint64_t>& estimate,
                                    std::uint32_t spus) {
  std::vector<std::uint32_t> order(estimate.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return estimate[a] > estimate[b]; });
  std::vector<std::uint32_t> work, fills;
  for (std::uint32_t j : order) (estimate[j] > 0 ? work : fills).push_back(j);
  const std::size_t first = std::min<std::size_t>(spus, work.size());
  std::vector<std::uint32_t> out(work.begin(), work.begin() + first);
  out.insert(out.end(), fills.begin(), fills.end());
  out.insert(out.end(), work.begin() + first, work.end());
  return out;
}

// "tile (x,y)" for one-tile jobs; "job J: N tiles from (x,y)" with --job-tiles.
std::string jobLabel(const FrameLayout& layout, std::uint32_t job) {
  const std::vector<std::uint32_t> tiles = layout.tilesOfJob(job);
  // Appended piece by piece: GCC 12 takes "(" + std::to_string(...) for an overlapping memcpy
  // (a -Wrestrict false positive).
  std::string first = "(";
  first += std::to_string(tiles.front() % layout.tilesX());
  first += ',';
  first += std::to_string(tiles.front() / layout.tilesX());
  first += ')';
  if (layout.jobTilesX * layout.jobTilesY == 1) return "tile " + first;
  return "job " + std::to_string(job) + ": " + std::to_string(tiles.size()) + " tiles from " +
         first;
}

}  // namespace

SpuEngine::SpuEngine(SpuEngineOptions options) : options_(options) {
  validate(options_);
}

void SpuEngine::prepare(const GBuffer& gbuffer, const apply::FieldSet& fields,
                        const apply::ApplySettings& settings) {
  gbuffer_ = &gbuffer;
  hostSpus_.clear();  // their MFCs point into the frame being replaced
  fieldsLoaded_ = fields.fields.size();
  frame_ = layOutFrame(gbuffer, fields, settings, options_.tile);
  frame_->layout.prefetchNormals = options_.prefetchNormals;
  FrameLayout& layout = frame_->layout;
  layout.jobTilesX = options_.jobTilesX;
  layout.jobTilesY = options_.jobTilesY;
  layout.largestTile = largestTileBuffers(layout);
  valid_.assign(gbuffer.pixels(), 0.0f);
  for (std::size_t i = 0; i < gbuffer.pixels(); ++i) {
    glm::dvec3 n;
    valid_[i] = apply::receiverAt(gbuffer, i, &n) ? 1.0f : 0.0f;
  }
  std::vector<std::uint64_t> perTile(layout.tileCount(), 0);
  if (layout.fieldCount > 0)
    perTile = tileEstimates(
        layout,
        frame_->memory.hostSpan<FieldCullRecord>(layout.cullTableEa).first(layout.fieldCount));
  if (layout.decals.count > 0) {  // the decals' rectangles weigh in like the fields'
    const std::vector<std::uint64_t> decals =
        tileEstimates(layout, frame_->memory.hostSpan<FieldCullRecord>(layout.decals.cullTableEa)
                                  .first(layout.decals.count));
    for (std::size_t t = 0; t < decals.size(); ++t) perTile[t] += decals[t];
  }
  layout.tileCandidates.clear();
  if (options_.binTiles)
    for (std::uint64_t e : perTile) layout.tileCandidates.push_back(e > 0);
  estimates_.assign(layout.jobCount(), 0);
  for (std::uint32_t j = 0; j < layout.jobCount(); ++j)
    for (std::uint32_t t : layout.tilesOfJob(j)) estimates_[j] += perTile[t];
  const Occlusion model = frame_->layout.settings.model;
  if (!options_.countCycles && (!costs_ || costs_->model != model))
    costs_ = KernelCosts::calibrate(model);
}

void SpuEngine::run(AoImage& out) {
  if (!frame_) throw std::logic_error("SpuEngine::run before prepare");
  const FrameLayout& layout = frame_->layout;
  const std::uint32_t jobs = layout.jobCount();
  std::vector<JobTrace> traces(jobs);
  std::vector<TileJobSummary> summaries(jobs);
  std::vector<std::exception_ptr> errors(jobs);
  std::atomic<std::uint32_t> next{0};
  std::atomic<bool> failed{false};
  const LocalStoreConfig store{options_.lsKib * kKiB, options_.reserveKib * kKiB};
  const KernelCosts* costs = costs_ ? &*costs_ : nullptr;

  std::uint32_t threads = options_.hostThreads;
  if (threads == 0)
    threads = std::min(options_.spus, std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1u, std::min(threads, jobs));
  while (hostSpus_.size() < threads)
    hostSpus_.push_back(std::make_unique<Spu>(store, frame_->memory));

  auto worker = [&](Spu& spu) {
    Mfc& mfc = spu.mfc;
    NativeMachine& native = spu.native;
    CountingMachine& counting = spu.counting;
    for (std::uint32_t j; !failed && (j = next++) < jobs;) {
      const std::string label = jobLabel(layout, j);
      try {
        mfc.beginJob(label);
        summaries[j] = options_.countCycles
                           ? runTileJob(counting, mfc, layout, j, nullptr, frame_->entryNames)
                           : runTileJob(native, mfc, layout, j, costs, frame_->entryNames);
        traces[j] = mfc.endJob();
      } catch (const LocalStoreOverflow& e) {
        errors[j] = std::make_exception_ptr(LocalStoreOverflow(
            "spu engine: " + label + " with --tile " + std::to_string(options_.tile) +
            (layout.jobTilesX * layout.jobTilesY > 1
                 ? " --job-tiles " + std::to_string(layout.jobTilesX) + "x" +
                       std::to_string(layout.jobTilesY)
                 : std::string()) +
            " and --ls-kib " + std::to_string(options_.lsKib) + ": " + e.what()));
      } catch (...) {
        errors[j] = std::current_exception();
      }
      if (errors[j]) {
        failed = true;
        if (mfc.inJob()) mfc.endJob();
      }
    }
  };
  {
    std::vector<std::jthread> pool;
    for (std::uint32_t t = 1; t < threads; ++t) pool.emplace_back(worker, std::ref(*hostSpus_[t]));
    worker(*hostSpus_[0]);
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);

  traces_ = std::move(traces);
  summaries_ = std::move(summaries);
  replayed_ = false;

  const GBuffer& g = *gbuffer_;
  out.width = g.width();
  out.height = g.height();
  out.ao.resize(g.pixels());
  out.valid = valid_;
  out.stdErr.clear();
  const std::span<const std::byte> ao = frame_->memory.hostBytes(layout.aoEa);
  std::array<float, 256> unorm{};
  for (unsigned b = 0; b < 256; ++b) unorm[b] = static_cast<float>(b) / 255.0f;
  for (int y = 0; y < g.height(); ++y) {
    const std::size_t row = g.index(0, y);
    const std::byte* bytes = ao.data() + std::size_t(y) * layout.aoPitch;
    float* dst = out.ao.data() + row;
    const float* valid = valid_.data() + row;
    for (int x = 0; x < g.width(); ++x)
      dst[x] = valid[x] != 0.0f ? unorm[std::to_integer<unsigned>(bytes[x])] : 1.0f;
  }
}

void SpuEngine::replay() const {
  if (replayed_ || !frame_) return;
  const FrameLayout& layout = frame_->layout;
  const std::uint32_t jobs = static_cast<std::uint32_t>(traces_.size());
  const LocalStoreConfig store{options_.lsKib * kKiB, options_.reserveKib * kKiB};
  TimingConfig timing = options_.timing;
  timing.spuCount = options_.spus;
  timing.clockHz = options_.clockGhz * 1e9;
  // The job list in the order the SPUs take it (jobOrder).
  std::vector<std::uint32_t> order(jobs);
  std::iota(order.begin(), order.end(), 0u);
  if (options_.orderJobs) order = jobOrder(estimates_, options_.spus);
  std::vector<JobTrace> scheduled(jobs);
  std::vector<TileJobSummary> scheduledSummaries(jobs);
  for (std::uint32_t k = 0; k < jobs; ++k) {
    scheduled[k] = traces_[order[k]];
    scheduledSummaries[k] = summaries_[order[k]];
  }
  timeline_ = simulate(scheduled, timing);
  stats_ = frameStats(scheduled, scheduledSummaries, timeline_);
  // Per-job statistics in tile order again.
  std::vector<SpuJobStats> inTileOrder(jobs);
  for (std::uint32_t k = 0; k < jobs; ++k) inTileOrder[order[k]] = std::move(stats_.jobs[k]);
  stats_.jobs = std::move(inTileOrder);
  stats_.tile = options_.tile;
  stats_.jobTilesX = options_.jobTilesX;
  stats_.jobTilesY = options_.jobTilesY;
  stats_.width = layout.width;
  stats_.height = layout.height;
  stats_.lsBytes = store.capacityBytes;
  stats_.reserveBytes = store.codeAndStackReserveBytes;
  stats_.fieldsLoaded = static_cast<std::uint32_t>(fieldsLoaded_);
  stats_.fieldsInTable = layout.fieldCount;
  stats_.countedEveryJob = options_.countCycles;
  stats_.normalsPrefetched = options_.prefetchNormals;
  replayed_ = true;
}

std::unique_ptr<SpuEngine> makeSpuEngine(const SpuEngineOptions& options) {
  return std::make_unique<SpuEngine>(options);
}

}  // namespace aof::spu
