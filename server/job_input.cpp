#include "server/job_input.h"

#include <fstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "server/field_cache.h"
#include "server/request_error.h"

namespace aof::server {
namespace fs = std::filesystem;

namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw RequestError(404, p.filename().string() + ": cannot be read");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw RequestError(400, p.filename().string() + ": read error");
  return bytes;
}

std::span<const std::byte> asBytes(std::string_view s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

}  // namespace

JobInputs::JobInputs(std::optional<SceneRoot> root, fs::path uploadsDir)
    : root_(std::move(root)), uploads_(std::move(uploadsDir)) {
  std::error_code ec;
  fs::create_directories(uploads_, ec);
  if (ec) throw Error(uploads_.string() + ": cannot create (" + ec.message() + ")");
}

void JobInputs::storeUpload(std::string_view bytes, const std::string& sha,
                            const std::string& where) {
  if (bytes.size() < 12 || bytes.substr(0, 4) != "glTF")
    throw RequestError(400,
                       where + ": the body is not a GLB (it must start with the 'glTF' magic)");
  checkSelfContained(asBytes(bytes), where);
  const fs::path p = uploads_ / (sha + ".glb");
  std::error_code ec;
  if (!fs::exists(p, ec)) writeFileAtomically(p, asBytes(bytes));
}

void JobInputs::removeUpload(const std::string& sha) {
  if (!isBakeKey(sha)) return;
  std::error_code ec;
  fs::remove(uploads_ / (sha + ".glb"), ec);
}

std::vector<std::string> JobInputs::storedUploads() const {
  std::vector<std::string> out;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(uploads_, ec))
    if (e.path().extension() == ".glb" && isBakeKey(e.path().stem().string()))
      out.push_back(e.path().stem().string());
  return out;
}

LoadedScene JobInputs::load(const JobInput& input, const bake::BakeOptions& options) const {
  LoadedScene loaded;
  try {
    if (input.kind == JobInput::Kind::Path) {
      if (!root_)
        throw RequestError(403, "this server has no --root, so it bakes uploaded GLB files only");
      const fs::path real = root_->resolve(input.path);
      const std::string bytes = readAll(real);
      root_->checkExternalFiles(asBytes(bytes), real);
      loaded.scene = std::make_shared<const Scene>(
          Scene::loadFromMemory(asBytes(bytes), input.displayName, real.parent_path()));
    } else {
      const std::string bytes = readAll(uploads_ / (input.upload + ".glb"));
      checkSelfContained(asBytes(bytes), input.displayName);
      loaded.scene = std::make_shared<const Scene>(Scene::loadFromMemory(
          asBytes(bytes), input.displayName, uploads_ / ".no-external-files"));
    }
    loaded.plans = bake::planBake(*loaded.scene, options);
  } catch (const RequestError&) {
    throw;
  } catch (const Error& e) {
    throw RequestError(400, e.what());
  }
  if (loaded.plans.empty())
    throw RequestError(
        400, input.displayName +
                 ": nothing to bake: no node carries extras.aofield and no objects were named");
  return loaded;
}

}  // namespace aof::server
