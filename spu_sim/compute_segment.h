// Records the SPU cycles a piece of kernel code took as a compute segment of the job trace.
#pragma once

#include <string_view>
#include <utility>

#include "spu_sim/dma.h"
#include "spu_sim/simd.h"

namespace aof::spu {

// Runs `body` and appends the cycles the machine counted for it to the Mfc's trace: from a
// drained pipeline until its last result is ready, so consecutive segments add up. With a
// NativeMachine the count is 0 and nothing is recorded. If `body` throws, nothing is.
template <SpuMachine M, class Body>
void computeSegment(M& machine, Mfc& mfc, std::string_view label, Body&& body) {
    machine.drainPipeline();
    const auto before = machine.counts().drainedCycles;
    std::forward<Body>(body)();
    mfc.recordCompute(machine.counts().drainedCycles - before, label);
}

}  // namespace aof::spu
