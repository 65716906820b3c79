// A Timeline as Chrome trace event JSON, for Perfetto (ui.perfetto.dev) or chrome://tracing.
#pragma once

#include <iosfwd>
#include <nlohmann/json_fwd.hpp>

#include "spu_sim/timeline.h"

namespace aof::spu {

// {"traceEvents": [...], "displayTimeUnit": "ns"}: per SPU a track "SPU n" with a slice per
// job body (compute, DMA waits and queue stalls nested in it), its atomic fetches and the
// prefetchable input it issued for the next job; its DMA transfers on tracks "SPU n DMA"
// (transfers overlap, so they spread over lanes "SPU n DMA", "SPU n DMA 2", ...).
// Timestamps are microseconds of simulated time.
nlohmann::json chromeTrace(const Timeline& timeline);
void writeChromeTrace(const Timeline& timeline, std::ostream& out);

}  // namespace aof::spu
