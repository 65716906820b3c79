#include "spu_sim/memory_bus.h"

#include <algorithm>
#include <limits>

namespace aof::spu {

MemoryBus::MemoryBus(std::uint32_t spuCount, double memoryBytesPerCycle, double spuBytesPerCycle)
    : spuCount_(spuCount),
      memoryBytesPerCycle_(memoryBytesPerCycle),
      spuBytesPerCycle_(spuBytesPerCycle) {}

void MemoryBus::add(std::size_t command, std::uint32_t spu, double dataStart, double bytes) {
  transfers_.push_back(Transfer{command, spu, std::max(dataStart, now_), bytes});
  ratesStale_ = true;
}

void MemoryBus::shareBandwidth() {
  std::vector<std::uint32_t> moving(spuCount_, 0);
  std::uint64_t sharing = 0;
  for (const Transfer& t : transfers_) {
    if (t.dataStart <= now_) {
      ++moving[t.spu];
      ++sharing;
    }
  }
  std::vector<bool> capped(spuCount_, false);
  double left = memoryBytesPerCycle_;
  double level = 0;
  while (sharing > 0) {
    level = left / static_cast<double>(sharing);
    bool cappedMore = false;
    for (std::uint32_t s = 0; s < spuCount_; ++s) {
      if (!capped[s] && moving[s] > 0 && moving[s] * level > spuBytesPerCycle_) {
        capped[s] = true;
        cappedMore = true;
        left -= spuBytesPerCycle_;
        sharing -= moving[s];
      }
    }
    if (!cappedMore) break;
  }
  for (Transfer& t : transfers_) {
    if (t.dataStart <= now_) {
      t.rate = capped[t.spu] ? spuBytesPerCycle_ / moving[t.spu] : level;
      t.finish = now_ + t.remaining / t.rate;
    } else {
      t.rate = 0;
    }
  }
  ratesStale_ = false;
}

double MemoryBus::nextEventTime() {
  if (ratesStale_) shareBandwidth();
  double next = std::numeric_limits<double>::infinity();
  for (const Transfer& t : transfers_) next = std::min(next, t.rate > 0 ? t.finish : t.dataStart);
  return next;
}

void MemoryBus::advanceTo(double t, std::vector<std::size_t>& finishedCommands) {
  // Rounding can leave a sliver of bytes on a transfer that is really done; a
  // thousandth of a byte is below anything the model resolves.
  constexpr double kDoneBytes = 1e-3;
  if (ratesStale_) shareBandwidth();
  const double elapsed = t - now_;
  for (Transfer& transfer : transfers_) {
    if (transfer.rate <= 0) continue;
    transfer.remaining = transfer.finish <= t ? 0.0 : transfer.remaining - transfer.rate * elapsed;
    if (transfer.remaining <= kDoneBytes) {
      transfer.remaining = 0;
      finishedCommands.push_back(transfer.command);
    }
  }
  std::erase_if(transfers_, [](const Transfer& transfer) {
    return transfer.rate > 0 && transfer.remaining == 0;
  });
  now_ = t;
  ratesStale_ = true;
}

}  // namespace aof::spu
