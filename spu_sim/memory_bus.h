// Internal to the timing model: main-memory bandwidth shared by the transfers in flight.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace aof::spu {

// Processor sharing: at any instant the transfers moving data split the memory bandwidth
// equally, except that one SPU's transfers together never exceed the per-SPU limit (the
// rest is shared among the other SPUs' transfers: max-min fairness). Rates change only
// at events, so the schedule is exact and deterministic.
class MemoryBus {
 public:
  MemoryBus(std::uint32_t spuCount, double memoryBytesPerCycle, double spuBytesPerCycle);

  // A transfer of `bytes` whose data starts moving at `dataStart` (not before now()).
  void add(std::size_t command, std::uint32_t spu, double dataStart, double bytes);
  // Earliest start or finish of a transfer; infinity when none is left.
  double nextEventTime();
  // Moves time on to `t` (at most nextEventTime()) and appends the command of every
  // transfer that finished by then, in the order the transfers were added.
  void advanceTo(double t, std::vector<std::size_t>& finishedCommands);
  double now() const { return now_; }
  bool idle() const { return transfers_.empty(); }

 private:
  struct Transfer {
    std::size_t command;
    std::uint32_t spu;
    double dataStart;
    double remaining;
    double rate = 0;
    double finish = 0;
  };
  void shareBandwidth();

  std::uint32_t spuCount_;
  double memoryBytesPerCycle_;
  double spuBytesPerCycle_;
  double now_ = 0;
  bool ratesStale_ = true;
  std::vector<Transfer> transfers_;
};

}  // namespace aof::spu
