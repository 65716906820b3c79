#include "spu_sim/simd_counting.h"

namespace aof::spu {

std::uint64_t CountingMachine::schedule(const InstructionTiming& timing,
                                        std::uint64_t operandsReady) {
  const std::uint64_t ready = std::max(operandsReady, origin_);
  std::uint64_t issue = 0;
  if (timing.pipe == Pipe::Odd && pairOpen_ && ready <= nextCycle_ - 1) {
    issue = nextCycle_ - 1;
    ++tally_.dualIssued;
    pairOpen_ = false;
  } else {
    issue = std::max(ready, nextCycle_);
    tally_.stallCycles += issue - nextCycle_;
    ++tally_.issueCycles;
    nextCycle_ = issue + 1;
    pairOpen_ = timing.pipe == Pipe::Even;
  }
  ++(timing.pipe == Pipe::Even ? tally_.even : tally_.odd);
  const std::uint64_t resultReady = issue + timing.latency;
  lastReady_ = std::max(lastReady_, resultReady);
  return resultReady;
}

CountingMachine::f4 CountingMachine::estimateAndInterpolate(NativeMachine::f4 value, f4 a) {
  const std::uint64_t estimate = schedule(InstructionClass::Estimate, a.ready);
  return {value, schedule(InstructionClass::Interpolate, std::max(a.ready, estimate))};
}

CountingMachine::GatherLoads CountingMachine::gatherLoads(std::span<const std::byte> table,
                                                          u4 byteOffsets) {
  GatherLoads out{native_.gather4(table, byteOffsets.value), {}};
  for (int j = 0; j < 4; ++j)
    out.ready[j] = schedule(InstructionClass::LoadStore, byteOffsets.ready);
  return out;
}

CountingMachine::GatherPlaced CountingMachine::gatherPlace(const GatherLoads& loads) {
  GatherPlaced out{loads.words, {}};
  for (int j = 0; j < 4; ++j) out.ready[j] = schedule(InstructionClass::Shuffle, loads.ready[j]);
  return out;
}

CountingMachine::u4 CountingMachine::gatherMerge(const GatherPlaced& p) {
  const std::uint64_t low =
      schedule(InstructionClass::FixedPoint, std::max(p.ready[0], p.ready[1]));
  const std::uint64_t high =
      schedule(InstructionClass::FixedPoint, std::max(p.ready[2], p.ready[3]));
  return {p.words, schedule(InstructionClass::FixedPoint, std::max(low, high))};
}

CountingMachine::u4 CountingMachine::gather4(std::span<const std::byte> table, u4 byteOffsets) {
  const NativeMachine::u4 words = native_.gather4(table, byteOffsets.value);
  // The loads first, then the shuffles, as the sequence is written by hand: a shuffle right
  // after its own load would wait out the load's latency four times.
  std::array<std::uint64_t, 4> quadword, placed;
  for (int j = 0; j < 4; ++j)
    quadword[j] = schedule(InstructionClass::LoadStore, byteOffsets.ready);
  for (int j = 0; j < 4; ++j) placed[j] = schedule(InstructionClass::Shuffle, quadword[j]);
  const std::uint64_t low = schedule(InstructionClass::FixedPoint, std::max(placed[0], placed[1]));
  const std::uint64_t high = schedule(InstructionClass::FixedPoint, std::max(placed[2], placed[3]));
  return {words, schedule(InstructionClass::FixedPoint, std::max(low, high))};
}

void CountingMachine::branch(bool hinted, bool taken) {
  schedule(InstructionClass::Branch, 0);
  if (hinted != taken) {
    ++tally_.mispredicts;
    tally_.stallCycles += timing_.branchMispredictPenalty;
    nextCycle_ += timing_.branchMispredictPenalty;
    pairOpen_ = false;
  }
}

void CountingMachine::scalarOp(Pipe pipe, std::uint32_t latency) {
  schedule(InstructionTiming{pipe, latency}, 0);
}

void CountingMachine::drainPipeline() {
  if (lastReady_ > nextCycle_) {
    tally_.stallCycles += lastReady_ - nextCycle_;
    nextCycle_ = lastReady_;
  }
  pairOpen_ = false;
}

InstructionCounts CountingMachine::counts() const {
  InstructionCounts counts = tally_;
  counts.cycles = nextCycle_ - origin_;
  counts.drainedCycles = std::max(nextCycle_, lastReady_) - origin_;
  return counts;
}

void CountingMachine::reset() {
  origin_ = std::max(nextCycle_, lastReady_);
  nextCycle_ = origin_;
  lastReady_ = origin_;
  pairOpen_ = false;
  tally_ = InstructionCounts{};
}

}  // namespace aof::spu
