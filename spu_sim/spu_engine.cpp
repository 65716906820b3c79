#include "spu_sim/spu_engine.h"

#include <atomic>
#include <exception>
#include <stdexcept>
#include <thread>

#include "spu_sim/dma.h"

namespace aof::spu {

void validate(const SpuEngineOptions& o) {
    if (o.spus < 1 || o.spus > 64) throw std::invalid_argument("--spus must be in 1..64, got " + std::to_string(o.spus));
    if (o.tile < 8 || o.tile > 256 || o.tile % 4 != 0)
        throw std::invalid_argument("--tile must be a multiple of 4 in 8..256, got " + std::to_string(o.tile));
    if (o.lsKib < 1 || o.lsKib > 65536)
        throw std::invalid_argument("--ls-kib must be in 1..65536, got " + std::to_string(o.lsKib));
    if (o.reserveKib >= o.lsKib)
        throw std::invalid_argument("the code-and-stack reserve (" + std::to_string(o.reserveKib) +
                                    " KiB) leaves nothing of --ls-kib " + std::to_string(o.lsKib));
    if (!(o.clockGhz > 0) || o.clockGhz > 100)
        throw std::invalid_argument("the SPU clock must be in (0, 100] GHz");
}

SpuEngine::SpuEngine(SpuEngineOptions options) : options_(options) { validate(options_); }

void SpuEngine::prepare(const GBuffer& gbuffer, const apply::FieldSet& fields, const apply::ApplySettings& settings) {
    gbuffer_ = &gbuffer;
    fieldsLoaded_ = fields.fields.size();
    frame_ = layOutFrame(gbuffer, fields, settings, options_.tile);
    frame_->layout.prefetchNormals = options_.prefetchNormals;
    const Occlusion model = frame_->layout.settings.model;
    if (!options_.countCycles && (!costs_ || costs_->model != model)) costs_ = KernelCosts::calibrate(model);
}

AoImage SpuEngine::run() {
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

    auto worker = [&] {
        LocalStore ls(store);
        Mfc mfc(ls, frame_->memory);
        NativeMachine native;
        CountingMachine counting;
        for (std::uint32_t j; !failed && (j = next++) < jobs;) {
            const std::string label =
                "tile (" + std::to_string(j % layout.tilesX()) + "," + std::to_string(j / layout.tilesX()) + ")";
            try {
                mfc.beginJob(label);
                summaries[j] = options_.countCycles
                                   ? runTileJob(counting, mfc, layout, j, nullptr, frame_->entryNames)
                                   : runTileJob(native, mfc, layout, j, costs, frame_->entryNames);
                traces[j] = mfc.endJob();
            } catch (const LocalStoreOverflow& e) {
                errors[j] = std::make_exception_ptr(LocalStoreOverflow(
                    "spu engine: " + label + " with --tile " + std::to_string(options_.tile) + " and --ls-kib " +
                    std::to_string(options_.lsKib) + ": " + e.what()));
            } catch (...) {
                errors[j] = std::current_exception();
            }
            if (errors[j]) {
                failed = true;
                if (mfc.inJob()) mfc.endJob();
            }
        }
    };
    std::uint32_t threads = options_.hostThreads;
    if (threads == 0) threads = std::min(options_.spus, std::max(1u, std::thread::hardware_concurrency()));
    threads = std::max(1u, std::min(threads, jobs));
    {
        std::vector<std::jthread> pool;
        for (std::uint32_t t = 1; t < threads; ++t) pool.emplace_back(worker);
        worker();
    }
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);

    TimingConfig timing = options_.timing;
    timing.spuCount = options_.spus;
    timing.clockHz = options_.clockGhz * 1e9;
    timeline_ = simulate(traces, timing);
    stats_ = frameStats(traces, summaries, timeline_);
    stats_.tile = options_.tile;
    stats_.width = layout.width;
    stats_.height = layout.height;
    stats_.lsBytes = store.capacityBytes;
    stats_.reserveBytes = store.codeAndStackReserveBytes;
    stats_.fieldsLoaded = static_cast<std::uint32_t>(fieldsLoaded_);
    stats_.fieldsInTable = layout.fieldCount;
    stats_.countedEveryJob = options_.countCycles;
    stats_.normalsPrefetched = options_.prefetchNormals;
    traces_ = std::move(traces);

    const GBuffer& g = *gbuffer_;
    AoImage out;
    out.width = g.width();
    out.height = g.height();
    out.ao.assign(g.pixels(), 1.0f);
    out.valid.assign(g.pixels(), 0.0f);
    const std::span<const std::byte> ao = frame_->memory.hostBytes(layout.aoEa);
    for (int y = 0; y < g.height(); ++y)
        for (int x = 0; x < g.width(); ++x) {
            const std::size_t i = g.index(x, y);
            glm::dvec3 n;
            if (!apply::receiverAt(g, i, &n)) continue;
            out.ao[i] = static_cast<float>(std::to_integer<unsigned>(ao[std::size_t(y) * layout.aoPitch + x])) / 255.0f;
            out.valid[i] = 1.0f;
        }
    return out;
}

std::unique_ptr<SpuEngine> makeSpuEngine(const SpuEngineOptions& options) { return std::make_unique<SpuEngine>(options); }

}  // namespace aof::spu
