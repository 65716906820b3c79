// A bake job: one scene and its options, the objects it bakes (each identified by its bake
// key), its state and timings.  This is what the journal keeps; what only a running server
// needs (the loaded scene, clocks) lives in the scheduler.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/manifest.h"
#include "server/bake_request.h"
#include "server/cached_field.h"

namespace aof::server {

enum class JobState { Queued, Running, Done, Failed, Cancelled };
std::string_view toString(JobState s);
std::optional<JobState> parseJobState(std::string_view s);
inline bool isFinished(JobState s) {
  return s == JobState::Done || s == JobState::Failed || s == JobState::Cancelled;
}

// Where an object's field came from: baked for this job, found in the cache, or shared with
// another job's bake of the same key that was already under way.
enum class ObjectSource { Pending, Baked, Cache, Shared };
std::string_view toString(ObjectSource s);

struct JobInput {
  enum class Kind { Path, Upload };
  Kind kind = Kind::Path;
  std::string path;         // Path: as requested, inside --root
  std::string upload;       // Upload: SHA-256 of the GLB, kept as DATA/uploads/<sha>.glb
  std::string displayName;  // the manifest's input.file
  std::string sceneHash;    // Scene::contentHash() when the job was submitted
};

struct JobObject {
  Placement place;
  std::string key;  // bakeKey()
  size_t voxels = 0;
  ObjectSource source = ObjectSource::Pending;
  std::optional<CachedField> field;  // once done
};

struct PhaseTimes {
  double queued = 0.0;  // accepted until its first bake started
  double load = 0.0;    // reading and planning the scene
  double bake = 0.0;    // first bake started until the last one finished
  double write = 0.0;   // writing fields into the cache
};

struct Job {
  std::string id;
  uint64_t version = 0;  // bumped on every change; the journal keeps the highest
  JobState state = JobState::Queued;
  std::string submittedAt;  // ISO 8601, UTC
  JobInput input;
  BakeRequest request;
  std::vector<JobObject> objects;
  PhaseTimes times;
  std::string error;
  std::string note;         // why a job ran again (a restart, a corrupt cache entry)
  nlohmann::json settings;  // the manifest's global settings, once done
  bool cached = false;      // every object came from the cache when it was submitted
  int runs = 0;

  size_t voxels() const;
  bool allResolved() const;
  // The output files of a done job: each field under its node's stem, then manifest.json.
  struct File {
    std::string name, sha256, node, role;
    uint64_t size = 0;
  };
  std::vector<File> fieldFiles() const;
  Manifest manifest() const;

  nlohmann::json journalRecord() const;             // {"id", "version", "job"}
  static Job fromJournal(const nlohmann::json& j);  // throws aof::Error
};

std::string newJobId();  // 32 random hex digits
std::string utcNow();    // "2024-05-01T12:00:00Z"

}  // namespace aof::server
