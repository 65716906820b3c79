// The result of replaying a frame's job traces on the simulated SPUs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "spu_sim/job_trace.h"

namespace aof::spu {

inline constexpr std::size_t kNoJob = std::numeric_limits<std::size_t>::max();

// Times are in SPU cycles from the start of the frame.
struct JobTiming {
  std::size_t job = 0;  // index in tile order
  std::string label;
  std::uint32_t spu = 0;
  double fetchStart = 0;     // the SPU asked the atomic counter and got this job
  double prefetchStart = 0;  // issuing its prefetchable input began
  double prefetchEnd = 0;
  double start = 0;  // its body
  double end = 0;
  double computeCycles = 0;     // its compute ops, prefetchable ones included
  double dmaWaitCycles = 0;     // stalled in its WaitTags ops
  double queueStallCycles = 0;  // stalled issuing its commands into a full MFC queue
  std::uint64_t bytesIn = 0;
  std::uint64_t bytesOut = 0;
  std::uint32_t commands = 0;
};

// busyCycles = compute + DMA wait + queue stall + atomic; idleCycles = frame - busy.
struct SpuTiming {
  std::uint32_t jobs = 0;
  double computeCycles = 0;
  double dmaWaitCycles = 0;  // WaitTags stalls and the final drain
  double queueStallCycles = 0;
  double atomicCycles = 0;
  double finish = 0;  // all its work and transfers done
  double busyCycles = 0;
  double idleCycles = 0;
};

enum class SegmentKind : std::uint8_t { AtomicFetch, Compute, DmaWait, QueueStall, Drain };
std::string_view segmentKindName(SegmentKind kind);

// One stretch of an SPU's time; `job` is kNoJob for a fetch that found no job left.
struct SpuSegment {
  std::uint32_t spu = 0;
  SegmentKind kind = SegmentKind::Compute;
  JobPhase phase = JobPhase::Body;
  std::size_t job = kNoJob;
  double start = 0;
  double end = 0;
  std::string label;
};

// One DMA command from issue to completion (a list command is one transfer).
struct DmaTransfer {
  std::uint32_t spu = 0;
  std::size_t job = 0;
  DmaKind kind = DmaKind::Get;
  std::uint32_t tag = 0;
  double start = 0;
  double end = 0;
  std::uint64_t bytes = 0;     // payload
  std::uint64_t busBytes = 0;  // whole lines touched, as charged to the bandwidth
  std::uint32_t elements = 1;
  std::string label;
};

struct Timeline {
  std::uint32_t spuCount = 0;
  double clockHz = 0;
  std::vector<JobTiming> jobs;  // in tile order
  std::vector<SpuTiming> spus;
  std::vector<SpuSegment> segments;
  std::vector<DmaTransfer> transfers;
  double frameCycles = 0;  // the last SPU's finish

  double frameMs() const;
  double cyclesToMicroseconds(double cycles) const;
  // Sum of compute over spuCount * frame.
  double utilisation() const;
  // Sum of DMA wait (final drains included) over spuCount * frame.
  double dmaWaitShare() const;
  // A few lines: frame time, utilisation, DMA wait share, one line per SPU.
  std::string summary() const;
};

}  // namespace aof::spu
