// The directory a server bakes scenes from (--root).  A request names a scene inside it; a
// name with "..", an absolute path elsewhere, or a symlink that leads out is refused, and so
// is a glTF whose buffers or images would be read from outside the root.
#pragma once

#include <filesystem>
#include <span>
#include <string>

namespace aof::server {

class SceneRoot {
 public:
  explicit SceneRoot(const std::filesystem::path& dir);  // throws aof::Error if not a directory
  const std::filesystem::path& dir() const { return dir_; }

  // The canonical path of a requested scene; throws RequestError (400, 403 or 404).
  std::filesystem::path resolve(const std::string& requested) const;
  // Throws RequestError 403 when one of the document's external files lies outside the root.
  void checkExternalFiles(std::span<const std::byte> sceneBytes,
                          const std::filesystem::path& scene) const;
  bool contains(const std::filesystem::path& canonicalPath) const;

 private:
  std::filesystem::path dir_;  // canonical
};

// An uploaded scene may not refer to any file: throws RequestError 400 naming the first one.
void checkSelfContained(std::span<const std::byte> sceneBytes, const std::string& where);

}  // namespace aof::server
