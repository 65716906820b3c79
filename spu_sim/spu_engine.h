// The apply as PS3 SPU tile jobs (docs/spu-engine.md): prepare() lays the frame out in the
// simulated main memory; run() runs every tile job functionally on host threads (one per
// simulated SPU, up to the host's cores), then replays their traces on the simulated SPUs
// for the frame's timeline. The result does not depend on the host threads or the job order.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "apply/engine.h"
#include "spu_sim/frame_memory.h"
#include "spu_sim/kernel_costs.h"
#include "spu_sim/spu_stats.h"
#include "spu_sim/timeline.h"
#include "spu_sim/timing.h"

namespace aof::spu {

struct SpuEngineOptions {
    std::uint32_t spus = 6;
    std::uint32_t tile = 64;  // pixels, a multiple of 4 in 8..256
    std::uint32_t lsKib = 256;
    std::uint32_t reserveKib = 32;  // code and stack
    double clockGhz = 3.2;
    TimingConfig timing;  // its spuCount and clockHz are taken from spus and clockGhz
    // Count every job's cycles on the CountingMachine (slower on the host) rather than
    // taking them from the per-loop model (kernel_costs.h); both give the same cycles to ~1%.
    bool countCycles = false;
    // Normals and receiver classes are prefetched with the depth (double-buffered) by every
    // tile job; false: fetched only by a tile where a field survives culling, which saves
    // 60% of the G-buffer traffic of the tiles without fields and makes the others wait once.
    bool prefetchNormals = true;
    std::uint32_t hostThreads = 0;  // 0: min(spus, host cores)
};

// Throws std::invalid_argument naming the option (as its command-line flag) that is wrong.
void validate(const SpuEngineOptions& options);

class SpuEngine final : public apply::Engine {
public:
    explicit SpuEngine(SpuEngineOptions options);

    std::string_view name() const override { return "spu"; }
    // Throws aof::Error for fields that are not RGBA8.
    void prepare(const GBuffer& gbuffer, const apply::FieldSet& fields, const apply::ApplySettings& settings) override;
    // Throws LocalStoreOverflow (naming the tile and the buffer) when a job does not fit.
    AoImage run() override;

    const SpuEngineOptions& options() const { return options_; }
    // Of the last run.
    const SpuFrameStats& stats() const { return stats_; }
    const Timeline& timeline() const { return timeline_; }
    const std::vector<JobTrace>& traces() const { return traces_; }
    // Of the last prepare.
    const FrameMemory& frame() const { return *frame_; }

private:
    SpuEngineOptions options_;
    const GBuffer* gbuffer_ = nullptr;
    std::size_t fieldsLoaded_ = 0;
    std::unique_ptr<FrameMemory> frame_;
    std::optional<KernelCosts> costs_;
    std::vector<JobTrace> traces_;
    Timeline timeline_;
    SpuFrameStats stats_;
};

std::unique_ptr<SpuEngine> makeSpuEngine(const SpuEngineOptions& options = {});

}  // namespace aof::spu
