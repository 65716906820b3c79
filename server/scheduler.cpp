#include "server/scheduler.h"

#include <algorithm>

#include "base/error.h"
#include "base/hash.h"
#include "server/request_error.h"

namespace aof::server {

using nlohmann::json;

struct Scheduler::Task {
  std::string key;
  bake::ObjectPlan plan;
  bake::BakeOptions options;
  std::shared_ptr<const Scene> scene;
  std::set<std::string> jobs;  // the jobs waiting for this bake
  bool running = false;
  std::atomic<bool> cancel{false};
  std::atomic<size_t> voxelsDone{0};
};

struct Scheduler::Live {
  Job job;
  std::shared_ptr<const Scene> scene;  // while the job has objects left to bake
  Clock::time_point accepted = Clock::now();
  std::optional<Clock::time_point> started;
};

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

size_t voxelsOf(const bake::ObjectPlan& p) {
  return static_cast<size_t>(p.res.x) * p.res.y * p.res.z;
}

// What --max-job-voxels counts: voxels at the default cube size; a voxel of a larger cube
// costs (cube / 32)^2 of them, as its render does (a job of res 16^3 at cube 1024 is a
// thousand of the same job at cube 32).
double voxelWorkOf(const bake::ObjectPlan& p) {
  const double scale = std::max(1.0, static_cast<double>(p.cube) / bake::kDefaultCube);
  return static_cast<double>(voxelsOf(p)) * scale * scale;
}

}  // namespace

Scheduler::Scheduler(SchedulerConfig config, JobInputs& inputs, FieldCache& cache, Metrics& metrics,
                     Log log)
    : config_(std::move(config)),
      inputs_(inputs),
      cache_(cache),
      metrics_(metrics),
      log_(std::move(log)) {
  if (config_.workers < 1) throw Error("--workers must be at least 1");
  const JournalReplay replay = Journal::replay(config_.journalFile);
  if (replay.skipped)
    log_("journal: skipped " + std::to_string(replay.skipped) +
         " unreadable line(s) (a write cut short by a crash)");
  std::vector<std::string> toResume;
  std::vector<std::string> finished;
  for (const json& rec : replay.records) {
    Job job;
    try {
      job = Job::fromJournal(rec.at("job"));
      job.version = rec.at("version").get<uint64_t>();
    } catch (const std::exception& e) {
      log_(std::string("journal: dropped a record: ") + e.what());
      continue;
    }
    if (!isFinished(job.state)) {
      if (job.state == JobState::Running)
        job.note = "interrupted by a server restart; baking again";
      job.state = JobState::Queued;
      ++job.version;
      toResume.push_back(job.id);
    } else {
      finished.push_back(job.id);
    }
    auto live = std::make_unique<Live>();
    live->job = std::move(job);
    order_.push_back(live->job.id);
    jobs_[live->job.id] = std::move(live);
  }
  for (size_t i = 0; finished.size() - i > config_.keepFinishedJobs; ++i) {
    jobs_.erase(finished[i]);
    order_.erase(std::find(order_.begin(), order_.end(), finished[i]));
  }
  for (size_t i = finished.size() > config_.keepFinishedJobs
                      ? finished.size() - config_.keepFinishedJobs
                      : 0;
       i < finished.size(); ++i)
    finishedOrder_.push_back(finished[i]);
  std::vector<json> records;
  for (const std::string& id : order_) records.push_back(jobs_.at(id)->job.journalRecord());
  journal_ = std::make_unique<Journal>(config_.journalFile, records);
  for (const std::string& sha : inputs_.storedUploads())
    if (!uploadInUse(sha)) inputs_.removeUpload(sha);
  inputs_.removeUnfinishedWrites();  // what a crash left of an upload being stored

  for (int i = 0; i < config_.workers; ++i)
    pools_.push_back(std::make_unique<bake::GlWorkerPool>(config_.backend, 1));
  glDescription_ = pools_.front()->description();
  if (!replay.records.empty())
    log_("journal: " + std::to_string(jobs_.size()) + " job(s) restored, " +
         std::to_string(toResume.size()) + " to resume");
  for (const std::string& id : toResume) resume(id);
  for (int i = 0; i < config_.workers; ++i) threads_.emplace_back([this, i] { workerLoop(i); });
}

Scheduler::~Scheduler() {
  stop();
}

void Scheduler::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& [key, task] : tasks_)
      if (task->running) task->cancel = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

bake::BakeOptions Scheduler::optionsOf(const Job& job) const {
  return job.request.bakeOptions(config_.backend);
}

json Scheduler::settingsJson(const bake::BakeOptions& options) const {
  json s = bake::bakeSettingsJson(options);
  s["gl_context"] = glDescription_;
  return s;
}

void Scheduler::append(const json& record) {
  try {
    journal_->append(record);
  } catch (const Error& e) {
    log_(e.what());
  }
}

void Scheduler::append(const std::vector<json>& records) {
  for (const json& r : records) append(r);
}

bool Scheduler::uploadInUse(const std::string& sha) const {
  if (pinnedUploads_.count(sha)) return true;
  for (const auto& [id, live] : jobs_) {
    const Job& j = live->job;
    if (j.input.kind == JobInput::Kind::Upload && j.input.upload == sha &&
        (j.state == JobState::Done || !isFinished(j.state)))
      return true;
  }
  return false;
}

Scheduler::Submitted Scheduler::submit(const BakeRequest& request, JobInput input,
                                       std::string_view uploadBytes) {
  const auto t0 = Clock::now();
  const bake::BakeOptions options = request.bakeOptions(config_.backend);
  // An upload stays pinned until its job is published, so that a job finishing meanwhile
  // does not delete the file this one is about to use.
  // A refused submission (422, 429, 503, a scene that cannot be baked) takes its upload with
  // it, unless another job or submission holds the same bytes.
  struct Pin {
    Scheduler* s = nullptr;
    std::string sha;
    bool committed = false;  // a job holds the upload now
    ~Pin() {
      if (!s) return;
      std::lock_guard lock(s->mutex_);
      s->pinnedUploads_.erase(s->pinnedUploads_.find(sha));
      if (!committed && !s->uploadInUse(sha)) s->inputs_.removeUpload(sha);
    }
  } pin;
  if (input.kind == JobInput::Kind::Upload) {
    input.upload = sha256Hex(std::as_bytes(std::span(uploadBytes.data(), uploadBytes.size())));
    {
      std::lock_guard lock(mutex_);
      pinnedUploads_.insert(input.upload);
    }
    pin.s = this;
    pin.sha = input.upload;
    inputs_.storeUpload(uploadBytes, input.upload, input.displayName);
  }
  LoadedScene loaded = inputs_.load(input, options);
  input.sceneHash = loaded.scene->contentHash();
  if (loaded.plans.size() > config_.maxJobObjects)
    throw RequestError(422, "the job has " + std::to_string(loaded.plans.size()) +
                                " objects; this server takes at most " +
                                std::to_string(config_.maxJobObjects) +
                                " per job (--max-job-objects)");
  size_t voxels = 0;
  double work = 0.0;
  for (const bake::ObjectPlan& p : loaded.plans) {
    voxels += voxelsOf(p);
    work += voxelWorkOf(p);
  }
  if (work > static_cast<double>(config_.maxJobVoxels))
    throw RequestError(
        422, "the job has " + std::to_string(voxels) + " voxels" +
                 (work > static_cast<double>(voxels)
                      ? " (" + std::to_string(static_cast<size_t>(work)) + " counted at cube " +
                            std::to_string(bake::kDefaultCube) + ")"
                      : std::string()) +
                 "; this server takes at most " + std::to_string(config_.maxJobVoxels) +
                 " per job (--max-job-voxels)");

  auto live = std::make_unique<Live>();
  Job& job = live->job;
  job.id = newJobId();
  job.submittedAt = utcNow();
  job.input = std::move(input);
  job.request = request;
  for (const bake::ObjectPlan& p : loaded.plans) {
    JobObject o;
    o.place = {p.name, p.node, p.stem, loaded.scene->nodes()[p.node].world};
    o.key = bake::bakeKey(p, options);
    o.voxels = voxelsOf(p);
    FieldCache::Miss miss;
    if (auto f = cache_.lookup(o.key, &miss)) {
      o.field = std::move(*f);
      o.source = ObjectSource::Cache;
    } else if (miss.dropped) {
      ++metrics_.cacheCorrupt;
      log_(miss.why + "; dropped, it will be baked again");
    } else if (!miss.why.empty()) {
      throw RequestError(503, miss.why + "; retry");
    }
    job.objects.push_back(std::move(o));
  }
  job.times.load = secondsSince(t0);
  job.cached = job.allResolved();
  if (job.cached) {
    job.state = JobState::Done;
    job.settings = settingsJson(options);
  } else {
    live->scene = loaded.scene;
  }
  job.version = 1;

  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw RequestError(503, "the server is shutting down");
    size_t active = admitting_;
    for (const auto& [id, l] : jobs_) active += isFinished(l->job.state) ? 0 : 1;
    if (!job.cached && active >= config_.maxActiveJobs)
      throw RequestError(429, "the queue is full (" + std::to_string(active) +
                                  " jobs queued or running; --max-queue " +
                                  std::to_string(config_.maxActiveJobs) + "); retry later");
    if (!job.cached) ++admitting_;
  }
  try {
    journal_->append(job.journalRecord());
  } catch (const Error& e) {
    std::lock_guard lock(mutex_);
    if (!job.cached) --admitting_;
    throw RequestError(503, std::string("cannot record the job: ") + e.what());
  }

  ++metrics_.jobsSubmitted;
  std::vector<json> records;
  Submitted out;
  {
    std::lock_guard lock(mutex_);
    if (!job.cached) --admitting_;
    for (const JobObject& o : job.objects) ++(o.field ? metrics_.cacheHits : metrics_.cacheMisses);
    const std::string id = job.id;
    Live& l = *live;
    order_.push_back(id);
    jobs_[id] = std::move(live);
    pin.committed = true;
    if (pin.s) metrics_.uploadBytes += uploadBytes.size();  // accepted uploads only
    if (!l.job.cached) schedule(l, loaded.plans, options, records);
    out.finished = l.job.cached;
    out.job = describeLocked(l);
    if (l.job.cached) retire(l, records);  // last: it may forget the job
  }
  append(records);
  return out;
}

void Scheduler::startRunning(Live& live, std::vector<json>& records) {
  if (live.job.state != JobState::Queued) return;
  live.job.state = JobState::Running;
  live.job.times.queued = secondsSince(live.accepted);
  live.started = Clock::now();
  ++live.job.runs;
  ++live.job.version;
  records.push_back(live.job.journalRecord());
}

void Scheduler::schedule(Live& live, const std::vector<bake::ObjectPlan>& plans,
                         const bake::BakeOptions& options, std::vector<json>& records) {
  const std::string& id = live.job.id;
  for (JobObject& o : live.job.objects) {
    if (o.field) continue;
    auto plan = std::find_if(plans.begin(), plans.end(), [&](const bake::ObjectPlan& p) {
      return p.node == o.place.nodeIndex;
    });
    if (plan == plans.end())
      throw Error("node '" + o.place.node + "' is no longer among the scene's objects");
    // A job from the journal may hold the key of an earlier build (the bake revision or the
    // format changed): it is baked, and keyed, as this build bakes it.
    o.key = bake::bakeKey(*plan, options);
    if (auto it = tasks_.find(o.key); it != tasks_.end()) {
      if (it->second->jobs.insert(id).second) ++metrics_.bakesShared;
      o.source = ObjectSource::Shared;
      if (it->second->running) startRunning(live, records);
      continue;
    }
    auto task = std::make_shared<Task>();
    task->key = o.key;
    task->plan = *plan;
    task->options = options;
    task->scene = live.scene;
    task->jobs.insert(id);
    tasks_[o.key] = task;
    ready_.push_back(task);
    o.source = ObjectSource::Baked;
  }
  wake_.notify_all();
}

void Scheduler::detach(Live& live) {
  for (const JobObject& o : live.job.objects) {
    if (o.field) continue;
    auto it = tasks_.find(o.key);
    if (it == tasks_.end()) continue;
    Task& t = *it->second;
    t.jobs.erase(live.job.id);
    if (!t.jobs.empty()) continue;
    if (t.running) {
      t.cancel = true;  // the worker notices within one chunk of voxels
    } else {
      ready_.erase(std::remove(ready_.begin(), ready_.end(), it->second), ready_.end());
      ++metrics_.bakesCancelled;
    }
    tasks_.erase(it);
  }
}

void Scheduler::complete(Live& live, std::vector<json>& records) {
  Job& job = live.job;
  if (!job.allResolved() || isFinished(job.state)) return;
  job.state = JobState::Done;
  job.settings = settingsJson(optionsOf(job));
  if (live.started) job.times.bake = secondsSince(*live.started);
  live.scene.reset();
  ++job.version;
  records.push_back(job.journalRecord());
  log_("job " + job.id + " done (" + std::to_string(job.objects.size()) + " object(s), " +
       job.input.displayName + ")");
  retire(live, records);
}

void Scheduler::fail(Live& live, const std::string& error, std::vector<json>& records) {
  Job& job = live.job;
  if (isFinished(job.state)) return;
  detach(live);
  job.state = JobState::Failed;
  job.error = error;
  if (live.started) job.times.bake = secondsSince(*live.started);
  live.scene.reset();
  ++job.version;
  records.push_back(job.journalRecord());
  log_("job " + job.id + " failed: " + error);
  retire(live, records);
}

void Scheduler::retire(Live& live, std::vector<json>& records) {
  const Job& job = live.job;
  if (job.input.kind == JobInput::Kind::Upload && job.state != JobState::Done &&
      !uploadInUse(job.input.upload))
    inputs_.removeUpload(job.input.upload);
  finishedOrder_.push_back(job.id);
  while (finishedOrder_.size() > config_.keepFinishedJobs) {
    const std::string old = finishedOrder_.front();
    finishedOrder_.pop_front();
    auto it = jobs_.find(old);
    if (it == jobs_.end()) continue;
    const Job gone = it->second->job;
    records.push_back({{"id", gone.id}, {"version", gone.version + 1}, {"deleted", true}});
    jobs_.erase(it);
    order_.erase(std::find(order_.begin(), order_.end(), old));
    if (gone.input.kind == JobInput::Kind::Upload && !uploadInUse(gone.input.upload))
      inputs_.removeUpload(gone.input.upload);
  }
}

void Scheduler::resume(const std::string& id) {
  Job job;
  {
    std::lock_guard lock(mutex_);
    job = jobs_.at(id)->job;
  }
  const bake::BakeOptions options = optionsOf(job);
  std::vector<json> records;
  LoadedScene loaded;
  std::string problem;
  try {
    loaded = inputs_.load(job.input, options);
    if (loaded.scene->contentHash() != job.input.sceneHash)
      problem = "the scene changed since the job was submitted; submit it again";
  } catch (const Error& e) {
    problem = std::string("cannot read the scene again: ") + e.what();
  }
  // Keys again, as this build computes them: the journal may come from a build whose bake
  // revision or format differed, and such a job must not be answered from the old entries.
  if (problem.empty())
    for (JobObject& o : job.objects) {
      auto plan =
          std::find_if(loaded.plans.begin(), loaded.plans.end(),
                       [&](const bake::ObjectPlan& p) { return p.node == o.place.nodeIndex; });
      if (plan == loaded.plans.end()) {
        problem = "node '" + o.place.node + "' is no longer among the scene's objects";
        break;
      }
      o.key = bake::bakeKey(*plan, options);
    }
  std::map<std::string, std::optional<CachedField>> found;
  if (problem.empty())
    for (const JobObject& o : job.objects) found[o.key] = cache_.lookup(o.key);
  {
    std::lock_guard lock(mutex_);
    Live& live = *jobs_.at(id);
    if (!problem.empty()) {
      fail(live, problem, records);
    } else {
      for (size_t k = 0; k < live.job.objects.size(); ++k) {
        JobObject& o = live.job.objects[k];
        o.key = job.objects[k].key;
        o.field = found[o.key];
        if (o.field && o.source == ObjectSource::Pending) o.source = ObjectSource::Cache;
      }
      live.scene = loaded.scene;
      live.accepted = Clock::now();
      try {
        schedule(live, loaded.plans, options, records);  // the compacted journal says queued
        complete(live, records);
      } catch (const Error& e) {
        fail(live, std::string("cannot be baked again: ") + e.what(), records);
      }
    }
  }
  append(records);
}

void Scheduler::workerLoop(int index) {
  bake::GlWorkerPool& pool = *pools_[index];
  for (;;) {
    std::shared_ptr<Task> task;
    std::vector<json> records;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !ready_.empty(); });
      if (stopping_) return;
      task = ready_.front();
      ready_.pop_front();
      task->running = true;
      ++busy_;
      for (const std::string& id : task->jobs) startRunning(*jobs_.at(id), records);
    }
    append(records);
    records.clear();

    std::optional<CachedField> field =
        cache_.lookup(task->key);  // baked meanwhile by an earlier bake
    const bool baked = !field;
    std::string error;
    bool cancelled = false;
    double writeSeconds = 0.0;
    if (baked) {
      try {
        bake::FieldBakeResult result = bake::bakeField(
            pool, bake::fieldRequest(task->plan, task->options),
            [&](size_t n) {
              task->voxelsDone += n;
              metrics_.addVoxels(n);
            },
            &task->cancel);
        const auto w0 = Clock::now();
        field = cache_.store(task->key, *task->scene,
                             bake::BakedObject{task->plan, std::move(result)}, task->options);
        writeSeconds = secondsSince(w0);
      } catch (const bake::Cancelled&) {
        cancelled = true;
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    {
      std::lock_guard lock(mutex_);
      finishTask(task, baked, field, error, cancelled, writeSeconds, records);
    }
    append(records);
  }
}

void Scheduler::finishTask(const std::shared_ptr<Task>& task, bool baked,
                           const std::optional<CachedField>& field, const std::string& error,
                           bool cancelled, double writeSeconds, std::vector<json>& records) {
  if (auto it = tasks_.find(task->key); it != tasks_.end() && it->second == task) tasks_.erase(it);
  --busy_;
  if (stopping_) return;  // the journal still says running: the job re-runs after a restart
  if (field)
    metrics_.bakesDone += baked ? 1 : 0;
  else if (cancelled)
    ++metrics_.bakesCancelled;
  else
    ++metrics_.bakesFailed;
  for (const std::string& id : task->jobs) {
    Live& live = *jobs_.at(id);
    if (field) {
      for (JobObject& o : live.job.objects)
        if (o.key == task->key && !o.field) o.field = field;
      live.job.times.write += writeSeconds;
      complete(live, records);
    } else {
      fail(live,
           "node '" + task->plan.name + "': " + (cancelled ? std::string("bake cancelled") : error),
           records);
    }
  }
}

json Scheduler::describe(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) throw RequestError(404, "no job '" + id + "'");
  return describeLocked(*it->second);
}

json Scheduler::list(size_t limit) const {
  std::lock_guard lock(mutex_);
  json out = json::array();
  for (auto it = order_.rbegin(); it != order_.rend() && out.size() < limit; ++it) {
    const Job& j = jobs_.at(*it)->job;
    out.push_back({{"id", j.id},
                   {"state", std::string(toString(j.state))},
                   {"scene", j.input.displayName},
                   {"submitted_at", j.submittedAt}});
  }
  return {{"jobs", out}};
}

json Scheduler::describeLocked(const Live& live) const {
  const Job& job = live.job;
  size_t done = 0, objectsDone = 0;
  json objects = json::array();
  for (const JobObject& o : job.objects) {
    json jo = {{"node", o.place.node}, {"node_index", o.place.nodeIndex},
               {"stem", o.place.stem}, {"bake_key", o.key},
               {"voxels", o.voxels},   {"source", std::string(toString(o.source))}};
    if (o.field) {
      done += o.voxels;
      ++objectsDone;
      json files = json::object();
      for (const auto& [role, name] : o.field->files)
        files[role] = placedFileName(name, o.place.stem);
      jo["files"] = files;
      jo["field"] = {{"settings", o.field->settings},
                     {"geometry_sha256", o.field->geometryHash},
                     {"triangles", o.field->triangles},
                     {"bake_seconds", o.field->bakeSeconds}};
    } else if (auto t = tasks_.find(o.key); t != tasks_.end() && t->second->jobs.count(job.id)) {
      done += std::min(o.voxels, t->second->voxelsDone.load());
    }
    objects.push_back(std::move(jo));
  }
  const size_t total = job.voxels();
  PhaseTimes times = job.times;
  if (job.state == JobState::Queued) times.queued = secondsSince(live.accepted);
  if (job.state == JobState::Running && live.started) times.bake = secondsSince(*live.started);

  json eta = nullptr;
  if (job.state == JobState::Done) {
    eta = 0.0;
  } else if (!isFinished(job.state)) {
    size_t ahead = 0;
    for (const auto& t : ready_) {
      if (t->jobs.count(job.id)) break;
      ahead += voxelsOf(t->plan);
    }
    const double rate = metrics_.voxelsPerSecond();
    if (rate > 0)
      eta =
          (static_cast<double>(total - done) + (job.state == JobState::Queued ? ahead : 0)) / rate;
  }

  json files = json::array();
  if (job.state == JobState::Done) {
    for (const Job::File& f : job.fieldFiles())
      files.push_back({{"name", f.name},
                       {"size", f.size},
                       {"sha256", f.sha256},
                       {"node", f.node},
                       {"role", f.role}});
    const std::string manifest = job.manifest().toJson().dump(2) + "\n";
    files.push_back(
        {{"name", "manifest.json"},
         {"size", manifest.size()},
         {"sha256", sha256Hex(std::as_bytes(std::span(manifest.data(), manifest.size())))},
         {"role", "manifest"}});
  }
  return {{"id", job.id},
          {"state", std::string(toString(job.state))},
          {"submitted_at", job.submittedAt},
          {"scene", job.input.displayName},
          {"scene_sha256", job.input.sceneHash},
          {"options", job.request.optionsJson()},
          {"progress",
           {{"voxels_done", done},
            {"voxels_total", total},
            {"objects_done", objectsDone},
            {"objects_total", job.objects.size()}}},
          {"eta_seconds", eta},
          {"timings",
           {{"queued", times.queued},
            {"load", times.load},
            {"bake", times.bake},
            {"write", times.write}}},
          {"error", job.error.empty() ? json(nullptr) : json(job.error)},
          {"note", job.note.empty() ? json(nullptr) : json(job.note)},
          {"cached", job.cached},
          {"runs", job.runs},
          {"gl", glDescription_},
          {"objects", objects},
          {"files", files}};
}

json Scheduler::cancel(const std::string& id) {
  std::vector<json> records;
  json out;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) throw RequestError(404, "no job '" + id + "'");
    Live& live = *it->second;
    Job& job = live.job;
    if (isFinished(job.state))
      throw RequestError(409, "job " + id + " is already " + std::string(toString(job.state)) +
                                  "; nothing to cancel");
    detach(live);
    job.state = JobState::Cancelled;
    if (live.started) job.times.bake = secondsSince(*live.started);
    live.scene.reset();
    ++job.version;
    records.push_back(job.journalRecord());
    log_("job " + id + " cancelled");
    out = describeLocked(live);
    retire(live, records);  // last: it may forget the job
  }
  append(records);
  return out;
}

Scheduler::File Scheduler::file(const std::string& id, const std::string& name) {
  std::string key, cachedName;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) throw RequestError(404, "no job '" + id + "'");
    const Job& job = it->second->job;
    if (job.state != JobState::Done)
      throw RequestError(409, "job " + id + " is " + std::string(toString(job.state)) +
                                  "; its files can be fetched once it is done");
    if (name == "manifest.json") {
      File f;
      f.bytes = job.manifest().toJson().dump(2) + "\n";
      f.sha256 = sha256Hex(std::as_bytes(std::span(f.bytes.data(), f.bytes.size())));
      f.contentType = "application/json";
      return f;
    }
    for (const JobObject& o : job.objects)
      for (const auto& [role, cached] : o.field->files)
        if (placedFileName(cached, o.place.stem) == name) {
          key = o.key;
          cachedName = cached;
        }
    if (key.empty()) throw RequestError(404, "job " + id + " has no file '" + name + "'");
  }
  std::string problem;
  std::optional<FieldCache::VerifiedFile> verified = cache_.openVerified(key, cachedName, &problem);
  if (!verified) {
    ++metrics_.cacheCorrupt;
    log_(problem + "; dropped; job " + id + " bakes it again");
    requeueAfterCorruption(id, key, problem);
    throw RequestError(
        503,
        problem +
            "; the field is being baked again: poll the job and fetch the file once it is done");
  }
  File f;
  f.sha256 = verified->sha256;
  f.stream = std::move(verified->stream);
  f.size = verified->size;
  f.contentType = "application/octet-stream";
  return f;
}

void Scheduler::requeueAfterCorruption(const std::string& id, const std::string& key,
                                       const std::string& problem) {
  Job job;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second->job.state != JobState::Done) return;
    job = it->second->job;
  }
  const bake::BakeOptions options = optionsOf(job);
  std::string failure;
  LoadedScene loaded;
  try {
    loaded = inputs_.load(job.input, options);
    if (loaded.scene->contentHash() != job.input.sceneHash)
      failure = "the scene changed since the job was submitted";
  } catch (const Error& e) {
    failure = std::string("its scene can no longer be read (") + e.what() + ")";
  }
  std::vector<json> records;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second->job.state != JobState::Done) return;
    Live& live = *it->second;
    finishedOrder_.erase(std::remove(finishedOrder_.begin(), finishedOrder_.end(), id),
                         finishedOrder_.end());
    for (JobObject& o : live.job.objects)
      if (o.key == key) o.field.reset();
    live.job.state = JobState::Queued;
    live.job.note = problem + "; baking again";
    live.accepted = Clock::now();
    live.started.reset();
    ++live.job.version;
    if (!failure.empty()) {
      fail(live, problem + " and " + failure + "; submit the job again", records);
    } else {
      live.scene = loaded.scene;
      try {
        schedule(live, loaded.plans, options, records);
        records.push_back(live.job.journalRecord());
      } catch (const Error& e) {
        fail(live,
             problem + " and it cannot be baked again (" + e.what() + "); submit the job again",
             records);
      }
    }
  }
  append(records);
}

Gauges Scheduler::gauges() const {
  Gauges g;
  std::lock_guard lock(mutex_);
  g.queueDepth = ready_.size();
  for (JobState s :
       {JobState::Queued, JobState::Running, JobState::Done, JobState::Failed, JobState::Cancelled})
    g.jobsByState[std::string(toString(s))] = 0;
  for (const auto& [id, live] : jobs_) ++g.jobsByState[std::string(toString(live->job.state))];
  g.workers = static_cast<int>(pools_.size());
  g.busyWorkers = busy_;
  g.cacheEntries = cache_.size();
  return g;
}

}  // namespace aof::server
