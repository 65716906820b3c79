// Records the SPU cycles a piece of kernel code took as a compute segment of the job trace.
#pragma once

#include <string_view>
#include <utility>

#include "spu_sim/dma.h"
#include "spu_sim/simd.h"

namespace aof::spu {

// Runs `body` and appends the cycles the machine counted for it (drained: results still in
// flight at the end count) to the Mfc's trace. With a NativeMachine the count is 0 and
// nothing is recorded. If `body` throws, nothing is recorded.
template <SpuMachine M, class Body>
void computeSegment(M& machine, Mfc& mfc, std::string_view label, Body&& body) {
    const auto before = machine.counts().drainedCycles;
    std::forward<Body>(body)();
    mfc.recordCompute(machine.counts().drainedCycles - before, label);
}

}  // namespace aof::spu
