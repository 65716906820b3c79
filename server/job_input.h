// Where the server reads a job's scene from: a file under --root (checked on every read,
// since files change) or an uploaded GLB kept in DATA/uploads/ under its SHA-256 until no
// job needs it.  Loading plans the bake with the job's options.
#pragma once

#include <filesystem>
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

class JobInputs {
 public:
  JobInputs(std::optional<SceneRoot> root, std::filesystem::path uploadsDir);

  bool hasRoot() const { return root_.has_value(); }
  // Keeps an uploaded GLB, whose SHA-256 is `sha256`, after checking it is one and embeds
  // everything it uses.
  void storeUpload(std::string_view bytes, const std::string& sha256, const std::string& where);
  void removeUpload(const std::string& sha256);
  std::vector<std::string> storedUploads() const;
  // Throws RequestError: 400 for a scene that cannot be baked, 403 / 404 for paths.
  LoadedScene load(const JobInput& input, const bake::BakeOptions& options) const;

 private:
  std::optional<SceneRoot> root_;
  std::filesystem::path uploads_;
};

}  // namespace aof::server
