// Jobs onto GL workers.  A job's objects become bakes keyed by their bake key: an object
// already in the cache is done at once, one whose key is already queued or baking joins that
// bake, and only the rest are queued.  N worker threads, each owning one warm GL context,
// take bakes in order.  Every change of a job is journaled; a restarted scheduler resumes
// queued and interrupted jobs.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bake_gl/worker_pool.h"
#include "server/field_cache.h"
#include "server/job.h"
#include "server/job_input.h"
#include "server/journal.h"
#include "server/metrics.h"

namespace aof::server {

struct SchedulerConfig {
  std::filesystem::path journalFile;
  int workers = 1;
  gl::Backend backend = gl::Backend::Auto;
  size_t maxActiveJobs = 1000;  // queued + running
  size_t maxJobVoxels = size_t{1} << 26;
  size_t maxJobObjects = 1024;
  size_t keepFinishedJobs = 10000;  // older finished jobs are forgotten
};

using Log = std::function<void(const std::string&)>;

class Scheduler {
 public:
  // Replays and compacts the journal, creates the workers' GL contexts (throws aof::Error when
  // one cannot be made) and resumes unfinished jobs.
  Scheduler(SchedulerConfig config, JobInputs& inputs, FieldCache& cache, Metrics& metrics,
            Log log);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  const std::string& glDescription() const { return glDescription_; }
  int workers() const { return static_cast<int>(pools_.size()); }

  struct Submitted {
    nlohmann::json job;
    bool finished = false;  // every object was cached: the job is done already
  };
  // Throws RequestError (4xx for the request, 503 when the server cannot accept it).
  // An upload's bytes come in `uploadBytes` (input.kind Upload); the scheduler keeps them.
  Submitted submit(const BakeRequest& request, JobInput input, std::string_view uploadBytes = {});
  nlohmann::json describe(const std::string& id) const;  // throws RequestError 404
  nlohmann::json list(size_t limit) const;               // newest first
  nlohmann::json cancel(const std::string& id);          // throws RequestError 404, 409

  struct File {
    std::string bytes, sha256, contentType;
    // A cached field is served from its verified file instead of `bytes`.
    std::shared_ptr<std::ifstream> stream;
    uintmax_t size = 0;
  };
  // A done job's output file, verified; a corrupt cache entry is dropped, the job goes back to
  // the queue, and RequestError 503 asks the client to wait for it and fetch again.
  File file(const std::string& id, const std::string& name);

  Gauges gauges() const;
  // Stops the workers; a bake under way is abandoned and re-runs when the server restarts.
  void stop();

 private:
  using Clock = std::chrono::steady_clock;
  struct Task;
  struct Live;

  void workerLoop(int index);
  void finishTask(const std::shared_ptr<Task>& task, bool baked,
                  const std::optional<CachedField>& field, const std::string& error, bool cancelled,
                  double writeSeconds, std::vector<nlohmann::json>& records);
  // Attaches the job's unresolved objects to bakes (joining or queueing); under mutex_.  A
  // job that joins a bake already under way is running from then on.
  void schedule(Live& live, const std::vector<bake::ObjectPlan>& plans,
                const bake::BakeOptions& options, std::vector<nlohmann::json>& records);
  // A queued job whose first bake starts: running, its queued time fixed; under mutex_.
  void startRunning(Live& live, std::vector<nlohmann::json>& records);
  void detach(Live& live);                                          // under mutex_
  void complete(Live& live, std::vector<nlohmann::json>& records);  // under mutex_: done or not yet
  void fail(Live& live, const std::string& error,
            std::vector<nlohmann::json>& records);  // under mutex_
  void retire(Live& live,
              std::vector<nlohmann::json>& records);  // under mutex_: a job just finished
  nlohmann::json describeLocked(const Live& live) const;
  void resume(const std::string& id);
  void requeueAfterCorruption(const std::string& id, const std::string& key,
                              const std::string& problem);
  void append(const std::vector<nlohmann::json>& records);
  void append(const nlohmann::json& record);
  bool uploadInUse(const std::string& sha) const;  // under mutex_
  bake::BakeOptions optionsOf(const Job& job) const;
  nlohmann::json settingsJson(const bake::BakeOptions& options) const;

  SchedulerConfig config_;
  JobInputs& inputs_;
  FieldCache& cache_;
  Metrics& metrics_;
  Log log_;
  std::unique_ptr<Journal> journal_;
  std::vector<std::unique_ptr<bake::GlWorkerPool>> pools_;  // one context each
  std::string glDescription_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::map<std::string, std::unique_ptr<Live>> jobs_;
  std::deque<std::string> order_;                       // ids, oldest first
  std::map<std::string, std::shared_ptr<Task>> tasks_;  // key -> the bake queued or running for it
  std::deque<std::shared_ptr<Task>> ready_;
  std::deque<std::string> finishedOrder_;     // finished jobs, oldest first (retention)
  std::multiset<std::string> pinnedUploads_;  // uploads of submissions not yet published
  size_t admitting_ = 0;                      // submissions past the queue check, not yet published
  int busy_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace aof::server
