// The trace-driven timing model: replays recorded job traces on N simulated SPUs.
#pragma once

#include <cstdint>
#include <vector>

#include "spu_sim/job_trace.h"
#include "spu_sim/main_memory.h"
#include "spu_sim/timeline.h"

namespace aof::spu {

struct TimingConfig {
  std::uint32_t spuCount = 6;
  double clockHz = 3.2e9;
  double atomicFetchCycles = 300;              // getllar + putllc on the shared job counter
  double dmaLatencyCycles = 320;               // per command or list element, before its data moves
  double spuBandwidthBytesPerSecond = 25.6e9;  // cap on one SPU's transfers together
  double memoryBandwidthBytesPerSecond = 25.6e9;  // XDR, shared by all SPUs
  std::uint32_t lineBytes = 128;                  // transfers are charged whole lines
  double listElementOverheadCycles = 16;  // element i of a list starts i * this after the command
  std::uint32_t queueDepth = 16;          // MFC command queue entries per SPU
  bool doubleBuffering = true;            // issue job k+1's prefetchable input before job k's body
};

// Bytes a transfer of `size` bytes at `ea` is charged: the whole lines it touches.
std::uint64_t busBytes(Ea ea, std::uint32_t size, std::uint32_t lineBytes);

// Deterministic: the same traces and config give the same Timeline. Throws
// std::invalid_argument for a bad config or a malformed trace.
Timeline simulate(const std::vector<JobTrace>& jobsInTileOrder, const TimingConfig& config = {});

}  // namespace aof::spu
