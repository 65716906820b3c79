#include "spu_sim/timeline.h"

#include <cstdio>
#include <string>

namespace aof::spu {

std::string_view segmentKindName(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::AtomicFetch:
      return "atomic fetch";
    case SegmentKind::Compute:
      return "compute";
    case SegmentKind::DmaWait:
      return "DMA wait";
    case SegmentKind::QueueStall:
      return "MFC queue stall";
    case SegmentKind::Drain:
      return "final drain";
  }
  return "?";
}

double Timeline::frameMs() const {
  return clockHz > 0 ? frameCycles / clockHz * 1e3 : 0.0;
}

double Timeline::cyclesToMicroseconds(double cycles) const {
  return clockHz > 0 ? cycles / clockHz * 1e6 : 0.0;
}

double Timeline::utilisation() const {
  if (frameCycles <= 0 || spuCount == 0) return 0.0;
  double compute = 0;
  for (const SpuTiming& spu : spus) compute += spu.computeCycles;
  return compute / (spuCount * frameCycles);
}

double Timeline::dmaWaitShare() const {
  if (frameCycles <= 0 || spuCount == 0) return 0.0;
  double wait = 0;
  for (const SpuTiming& spu : spus) wait += spu.dmaWaitCycles;
  return wait / (spuCount * frameCycles);
}

std::string Timeline::summary() const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "frame %.0f cycles = %.3f ms on %u SPUs at %.2f GHz, %zu jobs\n",
                frameCycles, frameMs(), spuCount, clockHz / 1e9, jobs.size());
  out += line;
  std::snprintf(line, sizeof line, "utilisation %.1f%%, DMA wait %.1f%%\n", 100 * utilisation(),
                100 * dmaWaitShare());
  out += line;
  for (std::size_t s = 0; s < spus.size(); ++s) {
    const SpuTiming& spu = spus[s];
    std::snprintf(
        line, sizeof line,
        "SPU %zu: %u jobs, compute %.0f, DMA wait %.0f, queue stall %.0f, atomic %.0f, idle %.0f\n",
        s, spu.jobs, spu.computeCycles, spu.dmaWaitCycles, spu.queueStallCycles, spu.atomicCycles,
        spu.idleCycles);
    out += line;
  }
  return out;
}

}  // namespace aof::spu
