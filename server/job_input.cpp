#include "server/job_input.h"

#include <algorithm>
#include <cctype>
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

// Plans a loaded scene; every aof::Error becomes a RequestError 400.
template <class LoadScene>
LoadedScene planned(LoadScene loadScene, const std::string& where,
                    const bake::BakeOptions& options) {
  LoadedScene loaded;
  try {
    loaded.scene = loadScene();
    loaded.plans = bake::planBake(*loaded.scene, options);
  } catch (const RequestError&) {
    throw;
  } catch (const Error& e) {
    throw RequestError(400, e.what());
  }
  if (loaded.plans.empty())
    throw RequestError(400, where + (options.objects.empty()
                                         ? ": nothing to bake: no node carries extras.aofield and "
                                           "no objects were named"
                                         : ": nothing to bake: the objects named are decals "
                                           "(extras.aodecal), and the server bakes fields only "
                                           "(bake decals locally)"));
  return loaded;
}

}  // namespace

std::string mediaType(std::string_view contentType) {
  std::string t(contentType.substr(0, contentType.find(';')));
  t.erase(std::remove_if(t.begin(), t.end(), [](unsigned char c) { return std::isspace(c); }),
          t.end());
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  return t;
}

std::optional<BodyKind> bodyKindOf(const std::string& type) {
  if (type == "model/gltf-binary" || type == "application/octet-stream") return BodyKind::Glb;
  if (type == "application/json") return BodyKind::Json;
  return std::nullopt;
}

Submission parseSubmission(BodyKind kind, const std::multimap<std::string, std::string>& query,
                           std::string_view body) {
  Submission s;
  if (kind == BodyKind::Glb) {
    s.request = parseUploadQuery(query);
    s.input.kind = JobInput::Kind::Upload;
    s.input.displayName = s.request.name.empty() ? "upload.glb" : s.request.name;
  } else {
    if (!query.empty())
      throw RequestError(400,
                         "query parameters go with GLB uploads; put the options in the JSON body");
    s.request = parseJsonRequest(body);
    s.input.kind = JobInput::Kind::Path;
    s.input.path = s.request.scene;
    s.input.displayName = s.request.scene;
  }
  return s;
}

void checkUpload(std::string_view bytes, const std::string& where) {
  if (bytes.size() < 12 || bytes.substr(0, 4) != "glTF")
    throw RequestError(400,
                       where + ": the body is not a GLB (it must start with the 'glTF' magic)");
  checkSelfContained(asBytes(bytes), where);
}

LoadedScene planUpload(std::string_view bytes, const std::string& where, const fs::path& noFilesDir,
                       const bake::BakeOptions& options) {
  return planned(
      [&] {
        checkSelfContained(asBytes(bytes), where);
        return std::make_shared<const Scene>(
            Scene::loadFromMemory(asBytes(bytes), where, noFilesDir));
      },
      where, options);
}

JobInputs::JobInputs(std::optional<SceneRoot> root, fs::path uploadsDir)
    : root_(std::move(root)), uploads_(std::move(uploadsDir)) {
  std::error_code ec;
  fs::create_directories(uploads_, ec);
  if (ec) throw Error(uploads_.string() + ": cannot create (" + ec.message() + ")");
}

void JobInputs::storeUpload(std::string_view bytes, const std::string& sha,
                            const std::string& where) {
  checkUpload(bytes, where);
  const fs::path p = uploads_ / (sha + ".glb");
  std::error_code ec;
  if (!fs::exists(p, ec)) writeFileAtomically(p, asBytes(bytes));
}

void JobInputs::removeUpload(const std::string& sha) {
  if (!isBakeKey(sha)) return;
  std::error_code ec;
  fs::remove(uploads_ / (sha + ".glb"), ec);
}

void JobInputs::removeUnfinishedWrites() {
  std::error_code ec;
  std::vector<fs::path> unfinished;
  for (const fs::directory_entry& e : fs::directory_iterator(uploads_, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with(".") && name.find(".glb.tmp") != std::string::npos)
      unfinished.push_back(e.path());
  }
  for (const fs::path& p : unfinished) fs::remove(p, ec);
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
  if (input.kind == JobInput::Kind::Upload)
    return planUpload(readAll(uploads_ / (input.upload + ".glb")), input.displayName,
                      uploads_ / ".no-external-files", options);
  if (!root_)
    throw RequestError(403, "this server has no --root, so it bakes uploaded GLB files only");
  return planned(
      [&] {
        const fs::path real = root_->resolve(input.path);
        const std::string bytes = readAll(real);
        root_->checkExternalFiles(asBytes(bytes), real);
        return std::make_shared<const Scene>(
            Scene::loadFromMemory(asBytes(bytes), input.displayName, real.parent_path()));
      },
      input.displayName, options);
}

}  // namespace aof::server
