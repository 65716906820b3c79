// Where the server reads a job's scene from: a file under --root (checked on every read,
// since files change) or an uploaded GLB kept in DATA/uploads/ under its SHA-256 until no
// job needs it.  Loading plans the bake with the job's options.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bake_gl/bake_scene.h"
#include "server/job.h"
#include "server/scene_root.h"

namespace aof::server {

struct LoadedScene {
  std::shared_ptr<const Scene> scene;
  std::vector<bake::ObjectPlan> plans;  // never empty
};

// POST /v1/bakes without the socket (http_api.cpp reads the request; the fuzz target
// tests/fuzz/fuzz_server_request.cpp calls these directly).
enum class BodyKind { Json, Glb };
// The media type of a Content-Type header: lower case, without parameters or blanks.
std::string mediaType(std::string_view contentType);
// The body a media type announces; nullopt for one the API does not take (415).
std::optional<BodyKind> bodyKindOf(const std::string& mediaType);
struct Submission {
  BakeRequest request;
  JobInput input;  // Path: the scene as requested; Upload: displayName (the body holds the GLB)
};
// The request and scene of a POST body with its decoded query; throws RequestError 400.
Submission parseSubmission(BodyKind kind, const std::multimap<std::string, std::string>& query,
                           std::string_view body);
// Throws RequestError 400 unless `bytes` are a GLB that embeds everything it uses.
void checkUpload(std::string_view bytes, const std::string& where);
// An uploaded GLB's scene planned with a job's options, as load() plans a stored upload;
// nothing outside the GLB is read (`noFilesDir` holds no files).  Throws RequestError 400.
LoadedScene planUpload(std::string_view bytes, const std::string& where,
                       const std::filesystem::path& noFilesDir, const bake::BakeOptions& options);

class JobInputs {
 public:
  JobInputs(std::optional<SceneRoot> root, std::filesystem::path uploadsDir);

  bool hasRoot() const { return root_.has_value(); }
  // Keeps an uploaded GLB, whose SHA-256 is `sha256`, after checking it is one and embeds
  // everything it uses.
  void storeUpload(std::string_view bytes, const std::string& sha256, const std::string& where);
  void removeUpload(const std::string& sha256);
  std::vector<std::string> storedUploads() const;
  // Removes the temporary files of uploads whose writing a crash cut short.
  void removeUnfinishedWrites();
  // Throws RequestError: 400 for a scene that cannot be baked, 403 / 404 for paths.
  LoadedScene load(const JobInput& input, const bake::BakeOptions& options) const;

 private:
  std::optional<SceneRoot> root_;
  std::filesystem::path uploads_;
};

}  // namespace aof::server
