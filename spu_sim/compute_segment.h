// Records the SPU cycles a piece of kernel code took as a compute segment of the job trace.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <utility>

#include "spu_sim/dma.h"
#include "spu_sim/kernel_costs.h"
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

// A job's compute segments: counted by the CountingMachine, or with the NativeMachine taken
// from the per-loop cost model (kernel_costs.h) applied to what the body did.
template <SpuMachine B>
class Segments {
 public:
  static constexpr bool kCounting = std::is_same_v<B, CountingMachine>;

  Segments(B& machine, Mfc& mfc, const KernelCosts* costs)
      : machine_(machine), mfc_(mfc), costs_(costs) {
    if (!kCounting && costs == nullptr)
      throw std::invalid_argument("the native machine needs the kernel cost model");
  }

  template <class Body, class Model>
  void operator()(std::string_view label, Body&& body, Model&& model) {
    std::uint64_t cycles = 0;
    if constexpr (kCounting) {
      machine_.drainPipeline();
      const auto before = machine_.counts().drainedCycles;
      std::forward<Body>(body)();
      cycles = machine_.counts().drainedCycles - before;
    } else {
      std::forward<Body>(body)();
      cycles = std::forward<Model>(model)(*costs_);
    }
    mfc_.recordCompute(cycles, label);
    recorded_ += cycles;
  }
  // The cycles of the segments recorded so far.
  std::uint64_t recorded() const { return recorded_; }

 private:
  B& machine_;
  Mfc& mfc_;
  const KernelCosts* costs_;
  std::uint64_t recorded_ = 0;
};

}  // namespace aof::spu
