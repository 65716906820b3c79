#include "server/job.h"

#include <ctime>
#include <random>

#include "base/error.h"

namespace aof::server {

using nlohmann::json;

std::string_view toString(JobState s) {
  switch (s) {
    case JobState::Queued:
      return "queued";
    case JobState::Running:
      return "running";
    case JobState::Done:
      return "done";
    case JobState::Failed:
      return "failed";
    case JobState::Cancelled:
      return "cancelled";
  }
  return "failed";
}

std::optional<JobState> parseJobState(std::string_view s) {
  for (JobState st :
       {JobState::Queued, JobState::Running, JobState::Done, JobState::Failed, JobState::Cancelled})
    if (toString(st) == s) return st;
  return std::nullopt;
}

std::string_view toString(ObjectSource s) {
  switch (s) {
    case ObjectSource::Pending:
      return "pending";
    case ObjectSource::Baked:
      return "baked";
    case ObjectSource::Cache:
      return "cache";
    case ObjectSource::Shared:
      return "shared";
  }
  return "pending";
}

size_t Job::voxels() const {
  size_t n = 0;
  for (const JobObject& o : objects) n += o.voxels;
  return n;
}

bool Job::allResolved() const {
  for (const JobObject& o : objects)
    if (!o.field) return false;
  return true;
}

std::vector<Job::File> Job::fieldFiles() const {
  std::vector<File> files;
  for (const JobObject& o : objects) {
    if (!o.field) continue;
    for (const auto& [role, name] : o.field->files)
      files.push_back({placedFileName(name, o.place.stem), o.field->sha256.at(name), o.place.node,
                       role, o.field->sizes.at(name)});
  }
  return files;
}

Manifest Job::manifest() const {
  Manifest m;
  m.toolVersion = toolVersion();
  m.inputFile = input.displayName;
  m.inputHash = input.sceneHash;
  m.settings = settings;
  for (const JobObject& o : objects)
    if (o.field) m.entries.push_back(placeField(*o.field, o.place));
  return m;
}

json Job::journalRecord() const {
  json objs = json::array();
  for (const JobObject& o : objects) {
    json jo = {{"node", o.place.node},
               {"node_index", o.place.nodeIndex},
               {"stem", o.place.stem},
               {"world", matrixJson(o.place.world)},
               {"key", o.key},
               {"voxels", o.voxels},
               {"source", std::string(toString(o.source))}};
    if (o.field) jo["field"] = o.field->toJson();
    objs.push_back(std::move(jo));
  }
  json in = {{"kind", input.kind == JobInput::Kind::Path ? "path" : "upload"},
             {"display_name", input.displayName},
             {"scene_sha256", input.sceneHash}};
  if (input.kind == JobInput::Kind::Path)
    in["path"] = input.path;
  else
    in["upload"] = input.upload;
  json job = {{"id", id},
              {"state", std::string(toString(state))},
              {"submitted_at", submittedAt},
              {"input", in},
              {"options", request.optionsJson()},
              {"objects", objs},
              {"timings",
               {{"queued", times.queued},
                {"load", times.load},
                {"bake", times.bake},
                {"write", times.write}}},
              {"error", error},
              {"note", note},
              {"settings", settings},
              {"cached", cached},
              {"runs", runs}};
  return {{"id", id}, {"version", version}, {"job", job}};
}

Job Job::fromJournal(const json& j) {
  try {
    Job job;
    job.id = j.at("id").get<std::string>();
    auto st = parseJobState(j.at("state").get<std::string>());
    if (!st) throw Error("unknown state");
    job.state = *st;
    job.submittedAt = j.at("submitted_at").get<std::string>();
    const json& in = j.at("input");
    job.input.kind =
        in.at("kind").get<std::string>() == "path" ? JobInput::Kind::Path : JobInput::Kind::Upload;
    if (job.input.kind == JobInput::Kind::Path)
      job.input.path = in.at("path").get<std::string>();
    else
      job.input.upload = in.at("upload").get<std::string>();
    job.input.displayName = in.at("display_name").get<std::string>();
    job.input.sceneHash = in.at("scene_sha256").get<std::string>();
    job.request = requestFromOptions(j.at("options"));
    for (const json& jo : j.at("objects")) {
      JobObject o;
      o.place.node = jo.at("node").get<std::string>();
      o.place.nodeIndex = jo.at("node_index").get<int>();
      o.place.stem = jo.at("stem").get<std::string>();
      o.place.world = matrixFromJson(jo.at("world"));
      o.key = jo.at("key").get<std::string>();
      o.voxels = jo.at("voxels").get<size_t>();
      const std::string source = jo.at("source").get<std::string>();
      for (ObjectSource s :
           {ObjectSource::Pending, ObjectSource::Baked, ObjectSource::Cache, ObjectSource::Shared})
        if (toString(s) == source) o.source = s;
      if (jo.contains("field")) o.field = CachedField::fromJson(jo["field"]);
      job.objects.push_back(std::move(o));
    }
    const json& t = j.at("timings");
    job.times = {t.at("queued").get<double>(), t.at("load").get<double>(),
                 t.at("bake").get<double>(), t.at("write").get<double>()};
    job.error = j.at("error").get<std::string>();
    job.note = j.value("note", std::string());
    job.settings = j.value("settings", json());
    job.cached = j.at("cached").get<bool>();
    job.runs = j.value("runs", 0);
    return job;
  } catch (const Error& e) {
    throw Error(std::string("journal: a job record is unreadable (") + e.what() + ")");
  } catch (const std::exception& e) {
    throw Error(std::string("journal: a job record is unreadable (") + e.what() + ")");
  }
}

std::string newJobId() {
  std::random_device rd;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  for (int i = 0; i < 4; ++i) {
    const unsigned v = rd();
    for (int b = 0; b < 8; ++b) id += kHex[(v >> (4 * b)) & 15];
  }
  return id;
}

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace aof::server
