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
#include "spu_sim/dma.h"
#include "spu_sim/frame_memory.h"
#include "spu_sim/kernel_costs.h"
#include "spu_sim/local_store.h"
#include "spu_sim/simd_counting.h"
#include "spu_sim/simd_native.h"
#include "spu_sim/spu_stats.h"
#include "spu_sim/timeline.h"
#include "spu_sim/timing.h"

namespace aof::spu {

struct SpuEngineOptions {
  std::uint32_t spus = 6;
  std::uint32_t tile = 64;  // pixels, a multiple of 4 in 8..256
  // A job covers jobTilesX x jobTilesY tiles and fetches each field's record and whole
  // texture once for all of them (--job-tiles WxH, each 1..16).
  std::uint32_t jobTilesX = 1, jobTilesY = 1;
  std::uint32_t lsKib = 256;
  std::uint32_t reserveKib = 32;  // code and stack
  double clockGhz = 3.2;
  TimingConfig timing;  // its spuCount and clockHz are taken from spus and clockGhz
  // Count every job's cycles on the CountingMachine (slower on the host) rather than
  // taking them from the per-loop model (kernel_costs.h); both give the same cycles (tested).
  bool countCycles = false;
  // Normals and receiver classes are prefetched with the depth (double-buffered) by every
  // tile job; false: fetched only by a tile where a field survives culling, which saves
  // 60% of the G-buffer traffic of the tiles without fields and makes the others wait once.
  bool prefetchNormals = true;
  std::uint32_t hostThreads = 0;  // 0: min(spus, host cores)
  // The SPUs take the jobs in the order of the PPU's estimate (the pixels of the job's tiles
  // that the fields' and decals' screen rectangles cover): a heaviest job per SPU, the jobs no
  // field reaches, then the rest heaviest first (spu_engine.cpp, jobOrder); false: tile order.
  bool orderJobs = true;
  // A tile that no field's or decal's screen rectangle reaches fetches nothing and gets 255s
  // (the PPU bins the rectangles into the job list); false: every tile fetches and culls.
  bool binTiles = true;
};

// Throws std::invalid_argument naming the option (as its command-line flag) that is wrong.
void validate(const SpuEngineOptions& options);

class SpuEngine final : public apply::Engine {
 public:
  explicit SpuEngine(SpuEngineOptions options);

  std::string_view name() const override { return "spu"; }
  // Throws aof::Error for fields that are not RGBA8.
  void prepare(const GBuffer& gbuffer, const apply::FieldSet& fields,
               const apply::ApplySettings& settings) override;
  // Throws LocalStoreOverflow (naming the tile and the buffer) when a job does not fit.
  using apply::Engine::run;
  void run(AoImage& out) override;

  const SpuEngineOptions& options() const { return options_; }
  // Of the last run (jobs in tile order; the timeline's jobs are in the order taken).
  // The timeline and the statistics come from replaying the last run's traces on the
  // simulated SPUs, done once when first asked for (not part of the host apply's time).
  const SpuFrameStats& stats() const {
    replay();
    return stats_;
  }
  const Timeline& timeline() const {
    replay();
    return timeline_;
  }
  const std::vector<JobTrace>& traces() const { return traces_; }
  // Of the last prepare.
  const FrameMemory& frame() const { return *frame_; }

 private:
  SpuEngineOptions options_;
  const GBuffer* gbuffer_ = nullptr;
  std::size_t fieldsLoaded_ = 0;
  std::unique_ptr<FrameMemory> frame_;
  std::optional<KernelCosts> costs_;
  std::vector<std::uint64_t> estimates_;
  std::vector<float> valid_;  // per pixel: 1 where the reference's receiverAt holds  // per job,
                              // the PPU's estimate (pixel-field rectangles)
  void replay() const;

  // A host thread's simulated SPU: its local store and MFC live from run to run, as an
  // SPU's do from frame to frame (made by the first run after a prepare).
  struct Spu {
    Spu(const LocalStoreConfig& store, MainMemory& memory) : ls(store), mfc(ls, memory) {}
    LocalStore ls;
    Mfc mfc;
    NativeMachine native;
    CountingMachine counting;
  };
  std::vector<std::unique_ptr<Spu>> hostSpus_;

  std::vector<JobTrace> traces_;
  std::vector<TileJobSummary> summaries_;
  mutable bool replayed_ = false;
  mutable Timeline timeline_;
  mutable SpuFrameStats stats_;
};

std::unique_ptr<SpuEngine> makeSpuEngine(const SpuEngineOptions& options = {});

}  // namespace aof::spu
