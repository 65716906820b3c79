#include "server/metrics.h"

#include <sstream>

namespace aof::server {

Metrics::Metrics() : start_(Clock::now()) {}

void Metrics::addVoxels(size_t n) {
  voxelsBaked += n;
  const auto now = Clock::now();
  std::lock_guard lock(mutex_);
  recent_.emplace_back(now, n);
  while (!recent_.empty() && now - recent_.front().first > kRateWindow) recent_.pop_front();
}

double Metrics::voxelsPerSecond() const {
  const auto now = Clock::now();
  std::lock_guard lock(mutex_);
  while (!recent_.empty() && now - recent_.front().first > kRateWindow) recent_.pop_front();
  size_t sum = 0;
  for (const auto& [t, n] : recent_) sum += n;
  const double window = std::min(std::chrono::duration<double>(kRateWindow).count(),
                                 std::chrono::duration<double>(now - start_).count());
  return window > 0 ? sum / window : 0.0;
}

void Metrics::countResponse(int status) {
  std::lock_guard lock(mutex_);
  ++responses_[status];
}

std::string Metrics::render(const Gauges& g) const {
  std::ostringstream o;
  auto metric = [&](const char* name, const char* type, const char* help) {
    o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
  };
  auto simple = [&](const char* name, const char* type, const char* help, auto value) {
    metric(name, type, help);
    o << name << ' ' << value << '\n';
  };
  simple("aofield_queue_depth", "gauge", "Object bakes waiting for a worker.", g.queueDepth);
  metric("aofield_jobs", "gauge", "Jobs the server knows, by state.");
  for (const auto& [state, n] : g.jobsByState)
    o << "aofield_jobs{state=\"" << state << "\"} " << n << '\n';
  simple("aofield_jobs_submitted_total", "counter", "Jobs accepted.", jobsSubmitted.load());
  simple("aofield_workers", "gauge", "Worker threads, each with its own GL context.", g.workers);
  simple("aofield_workers_busy", "gauge", "Workers baking right now.", g.busyWorkers);
  simple("aofield_voxels_baked_total", "counter", "Voxels baked.", voxelsBaked.load());
  std::ostringstream rate;
  rate.precision(6);
  rate << voxelsPerSecond();
  simple("aofield_voxels_per_second", "gauge", "Voxels baked per second over the last 30 seconds.",
         rate.str());
  simple("aofield_cache_hits_total", "counter",
         "Objects found in the cache when their job was submitted.", cacheHits.load());
  simple("aofield_cache_misses_total", "counter",
         "Objects that were not in the cache when their job was submitted.", cacheMisses.load());
  simple("aofield_bakes_shared_total", "counter",
         "Cache misses that joined a bake of the same key already under way.", bakesShared.load());
  metric("aofield_bakes_total", "counter", "Object bakes that ended, by result.");
  o << "aofield_bakes_total{result=\"done\"} " << bakesDone.load() << '\n';
  o << "aofield_bakes_total{result=\"failed\"} " << bakesFailed.load() << '\n';
  o << "aofield_bakes_total{result=\"cancelled\"} " << bakesCancelled.load() << '\n';
  simple("aofield_cache_entries", "gauge", "Fields in the cache.", g.cacheEntries);
  simple("aofield_cache_corrupt_total", "counter",
         "Cache entries dropped because a file failed its SHA-256 check.", cacheCorrupt.load());
  simple("aofield_uploads_in_flight", "gauge", "GLB uploads being received.", g.uploadsInFlight);
  simple("aofield_upload_bytes_total", "counter", "Bytes of GLB uploads accepted.",
         uploadBytes.load());
  metric("aofield_http_responses_total", "counter", "HTTP responses, by status code.");
  {
    std::lock_guard lock(mutex_);
    for (const auto& [status, n] : responses_)
      o << "aofield_http_responses_total{code=\"" << status << "\"} " << n << '\n';
  }
  std::ostringstream up;
  up.precision(6);
  up << std::chrono::duration<double>(Clock::now() - start_).count();
  simple("aofield_uptime_seconds", "gauge", "Seconds since the server started.", up.str());
  return o.str();
}

}  // namespace aof::server
