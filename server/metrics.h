// The server's counters, and their rendering in the Prometheus text format (version 0.0.4).
// Counters are atomics bumped from any thread; gauges are sampled from the scheduler when
// /metrics is read.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>

namespace aof::server {

struct Gauges {
  size_t queueDepth = 0;  // object bakes waiting for a worker
  std::map<std::string, size_t> jobsByState;
  int workers = 0;
  int busyWorkers = 0;
  size_t cacheEntries = 0;
  int uploadsInFlight = 0;
};

class Metrics {
 public:
  Metrics();

  std::atomic<uint64_t> jobsSubmitted{0};
  std::atomic<uint64_t> cacheHits{0};    // objects found in the cache at submission
  std::atomic<uint64_t> cacheMisses{0};  // objects that needed a bake
  std::atomic<uint64_t> bakesShared{0};  // misses that joined a bake already queued or running
  std::atomic<uint64_t> bakesDone{0};
  std::atomic<uint64_t> bakesFailed{0};
  std::atomic<uint64_t> bakesCancelled{0};
  std::atomic<uint64_t> cacheCorrupt{0};  // entries dropped because a file failed its SHA-256
  std::atomic<uint64_t> voxelsBaked{0};
  std::atomic<uint64_t> uploadBytes{0};

  void addVoxels(size_t n);        // as chunks finish
  double voxelsPerSecond() const;  // over the last kRateWindow
  void countResponse(int status);
  std::string render(const Gauges& g) const;

  static constexpr std::chrono::seconds kRateWindow{30};

 private:
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start_;
  mutable std::mutex mutex_;
  mutable std::deque<std::pair<Clock::time_point, size_t>> recent_;
  std::map<int, uint64_t> responses_;
};

}  // namespace aof::server
