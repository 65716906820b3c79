#include "server/scene_root.h"

#include <algorithm>
#include <cctype>

#include "base/error.h"
#include "server/gltf_uris.h"
#include "server/request_error.h"

namespace aof::server {
namespace fs = std::filesystem;

namespace {

bool hasDotDot(const fs::path& p) {
  return std::any_of(p.begin(), p.end(), [](const fs::path& part) { return part == ".."; });
}

bool hasSceneExtension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".glb" || ext == ".gltf";
}

bool isUnder(const fs::path& path, const fs::path& dir) {
  auto p = path.begin();
  for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
    if (d->empty()) continue;  // the trailing empty element of "dir/"
    if (p == path.end() || *p != *d) return false;
  }
  return true;
}

std::vector<ExternalUri> urisOrBadRequest(std::span<const std::byte> bytes,
                                          const std::string& where) {
  try {
    return externalUris(bytes, where);
  } catch (const RequestError&) {
    throw;
  } catch (const Error& e) {
    throw RequestError(400, e.what());
  }
}

}  // namespace

SceneRoot::SceneRoot(const fs::path& dir) {
  std::error_code ec;
  dir_ = fs::canonical(dir, ec);
  if (ec || !fs::is_directory(dir_)) throw Error("--root " + dir.string() + ": not a directory");
}

bool SceneRoot::contains(const fs::path& canonicalPath) const {
  return isUnder(canonicalPath, dir_);
}

fs::path SceneRoot::resolve(const std::string& requested) const {
  if (requested.empty()) throw RequestError(400, "'scene' is empty");
  if (requested.find('\0') != std::string::npos)
    throw RequestError(400, "'scene' holds a NUL byte");
  const fs::path asked(requested);
  if (hasDotDot(asked))
    throw RequestError(403, "scene '" + requested + "': '..' is not allowed in scene paths");
  const fs::path candidate = (asked.is_absolute() ? asked : dir_ / asked).lexically_normal();
  if (!isUnder(candidate, dir_))
    throw RequestError(403, "scene '" + requested + "' lies outside the server's --root");
  if (!hasSceneExtension(candidate))
    throw RequestError(400, "scene '" + requested + "': expected a .glb or .gltf file");
  std::error_code ec;
  fs::path real = fs::canonical(candidate, ec);
  if (ec) throw RequestError(404, "scene '" + requested + "' not found under the server's --root");
  if (!isUnder(real, dir_))
    throw RequestError(
        403, "scene '" + requested + "' resolves outside the server's --root (through a symlink)");
  if (!fs::is_regular_file(real, ec))
    throw RequestError(400, "scene '" + requested + "' is not a regular file");
  return real;
}

void SceneRoot::checkExternalFiles(std::span<const std::byte> bytes, const fs::path& scene) const {
  for (const ExternalUri& u : urisOrBadRequest(bytes, scene.filename().string())) {
    const fs::path ref(u.uri);
    if (u.uri.find("://") != std::string::npos || u.uri.rfind("file:", 0) == 0)
      throw RequestError(403, scene.filename().string() + ": " + u.what + " refers to '" + u.uri +
                                  "'; only files under the server's --root can be read");
    std::error_code ec;
    const fs::path real =
        fs::weakly_canonical(ref.is_absolute() ? ref : scene.parent_path() / ref, ec);
    if (ec || !isUnder(real, dir_))
      throw RequestError(403, scene.filename().string() + ": " + u.what + " refers to '" + u.uri +
                                  "', which lies outside the server's --root");
  }
}

void checkSelfContained(std::span<const std::byte> bytes, const std::string& where) {
  const std::vector<ExternalUri> uris = urisOrBadRequest(bytes, where);
  if (!uris.empty())
    throw RequestError(400, where + ": " + uris[0].what + " refers to the file '" + uris[0].uri +
                                "'; an uploaded GLB must embed everything it uses");
}

}  // namespace aof::server
