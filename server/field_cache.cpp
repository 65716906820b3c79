#include "server/field_cache.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "server/request_error.h"

namespace aof::server {
namespace fs = std::filesystem;

namespace {

constexpr const char* kEntryFile = "entry.json";

std::string randomTag() {
  std::random_device rd;
  std::stringstream ss;
  ss << std::hex << rd() << rd();
  return ss.str();
}

void removeQuietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

// Out of file handles (a flood of connections, a busy machine) says nothing about an entry.
bool outOfFiles(int err) {
  return err == EMFILE || err == ENFILE;
}

std::string outOfFilesMessage(const std::string& key, const std::string& name, int err) {
  return "cache entry " + key + ": " + name + " cannot be opened just now (" + std::strerror(err) +
         ")";
}

// The stream's SHA-256 to its end (nullopt on a read error), and how many bytes it held.
std::optional<std::string> sha256Of(std::istream& in, uintmax_t* bytes = nullptr) {
  if (!in) return std::nullopt;
  Sha256 h;
  std::vector<char> chunk(size_t{1} << 20);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    const size_t n = static_cast<size_t>(in.gcount());
    h.update(std::as_bytes(std::span(chunk.data(), n)));
    if (bytes) *bytes += n;
  }
  if (in.bad()) return std::nullopt;
  return h.hex();
}

void syncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

bool isBakeKey(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

FieldCache::FieldCache(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw Error(dir_.string() + ": cannot create the cache directory (" + ec.message() + ")");
  removeQuietly(dir_ / ".staging");
  removeQuietly(dir_ / ".trash");
  fs::create_directories(dir_ / ".staging");
  for (const fs::directory_entry& shard : fs::directory_iterator(dir_)) {
    if (!shard.is_directory() || shard.path().filename().string().size() != 2) continue;
    for (const fs::directory_entry& entry : fs::directory_iterator(shard.path())) {
      const std::string key = entry.path().filename().string();
      if (isBakeKey(key) && key.compare(0, 2, shard.path().filename().string()) == 0 &&
          fs::exists(entry.path() / kEntryFile))
        keys_.insert(key);
      else
        removeQuietly(entry.path());  // not an entry this server wrote
    }
  }
}

size_t FieldCache::size() const {
  std::lock_guard lock(mutex_);
  return keys_.size();
}

fs::path FieldCache::entryDir(const std::string& key) const {
  return dir_ / key.substr(0, 2) / key;
}

std::optional<FieldCache::FileState> FieldCache::fileState(const fs::path& p) const {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  return FileState{static_cast<uintmax_t>(st.st_size), static_cast<uintmax_t>(st.st_ino),
                   static_cast<long long>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec};
}

std::optional<CachedField> FieldCache::readEntry(const std::string& key, Miss* miss) const {
  {
    std::lock_guard lock(mutex_);
    if (!keys_.count(key)) return std::nullopt;
    if (auto it = entries_.find(key); it != entries_.end()) return it->second;
  }
  std::ifstream in(entryDir(key) / kEntryFile);
  if (!in && outOfFiles(errno)) {
    if (miss) *miss = {outOfFilesMessage(key, kEntryFile, errno), false};
    return std::nullopt;
  }
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  try {
    if (j.is_discarded()) throw Error("entry.json is not valid JSON");
    CachedField f = CachedField::fromJson(j);
    if (f.key != key) throw Error("entry.json names another key");
    return f;
  } catch (const Error& e) {
    if (miss) *miss = {"cache entry " + key + ": " + e.what(), true};
    return std::nullopt;
  }
}

std::optional<CachedField> FieldCache::lookup(const std::string& key, Miss* miss) {
  Miss why;
  std::optional<CachedField> f = readEntry(key, &why);
  auto unusable = [&](Miss m) -> std::optional<CachedField> {
    if (m.dropped) drop(key);
    if (miss) *miss = std::move(m);
    return std::nullopt;
  };
  if (!f) return why.why.empty() ? std::nullopt : unusable(why);
  std::map<std::string, FileState> states;
  bool known;
  {
    std::lock_guard lock(mutex_);
    auto it = verified_.find(key);
    known = it != verified_.end();
    if (known) states = it->second;
  }
  bool same = known;
  std::map<std::string, FileState> now;
  for (const auto& [role, name] : f->files) {
    const auto st = fileState(entryDir(key) / name);
    if (!st) return unusable({"cache entry " + key + ": " + name + " is missing", true});
    now[name] = *st;
    if (!known || !states.count(name) || !(states[name] == *st)) same = false;
  }
  if (!same) {
    for (const auto& [role, name] : f->files) {
      std::ifstream in(entryDir(key) / name, std::ios::binary);
      if (!in && outOfFiles(errno)) return unusable({outOfFilesMessage(key, name, errno), false});
      const std::optional<std::string> digest = sha256Of(in);
      if (digest != f->sha256.at(name) || now[name].size != f->sizes.at(name))
        return unusable(
            {"cache entry " + key + ": " + name + " does not match its SHA-256 (corrupt)", true});
    }
  }
  std::lock_guard lock(mutex_);
  if (!keys_.count(key)) return std::nullopt;  // dropped meanwhile
  verified_[key] = now;
  entries_[key] = *f;
  return f;
}

CachedField FieldCache::store(const std::string& key, const Scene& scene,
                              const bake::BakedObject& baked, const bake::BakeOptions& options) {
  if (auto existing = lookup(key)) return *existing;
  const fs::path staging = dir_ / ".staging" / (key + "-" + randomTag());
  fs::create_directories(staging);
  struct Cleanup {
    fs::path p;
    ~Cleanup() { removeQuietly(p); }
  } cleanup{staging};

  bake::BakedObject generic{baked.plan, baked.result};
  generic.plan.stem = kCachedStem;
  const ManifestEntry e = bake::writeBakedObject(scene, generic, options, staging);
  CachedField f;
  f.key = key;
  f.files = e.files;
  f.sha256 = e.sha256;
  for (const auto& [role, name] : e.files) f.sizes[name] = fs::file_size(staging / name);
  f.settings = e.settings;
  f.geometryHash = e.geometryHash;
  f.triangles = e.triangles;
  f.bakeSeconds = e.bakeSeconds;
  writeFileAtomically(staging / kEntryFile, f.toJson().dump(2) + "\n");

  const fs::path target = entryDir(key);
  if (fs::create_directories(target.parent_path())) syncDirectory(dir_);
  std::error_code ec;
  fs::rename(staging, target, ec);
  if (ec) {
    if (auto existing = lookup(key))
      return *existing;  // another bake of the same key got there first
    throw Error(target.string() + ": cannot move the baked field into the cache (" + ec.message() +
                ")");
  }
  syncDirectory(target.parent_path());
  std::map<std::string, FileState> states;
  for (const auto& [role, name] : f.files)
    if (auto st = fileState(target / name)) states[name] = *st;
  std::lock_guard lock(mutex_);
  keys_.insert(key);
  entries_[key] = f;
  verified_[key] = states;
  return f;
}

std::optional<FieldCache::VerifiedFile> FieldCache::openVerified(const std::string& key,
                                                                 const std::string& fileName,
                                                                 std::string* problem) {
  Miss why;
  std::optional<CachedField> f = readEntry(key, &why);
  auto fail = [&](const std::string& message) -> std::optional<VerifiedFile> {
    drop(key);
    if (problem) *problem = message;
    return std::nullopt;
  };
  auto refuseForNow = [](const std::string& message) {
    throw RequestError(503, message + "; retry");
  };
  if (!f && !why.why.empty() && !why.dropped) refuseForNow(why.why);
  if (!f) return fail(why.why.empty() ? "cache entry " + key + " is missing" : why.why);
  auto expected = f->sha256.find(fileName);
  if (expected == f->sha256.end()) return fail("cache entry " + key + " has no file " + fileName);
  VerifiedFile out;
  out.stream = std::make_shared<std::ifstream>(entryDir(key) / fileName, std::ios::binary);
  std::ifstream& in = *out.stream;
  if (!in && outOfFiles(errno)) refuseForNow(outOfFilesMessage(key, fileName, errno));
  if (!in) return fail("cache entry " + key + ": " + fileName + " is missing");
  const std::optional<std::string> digest = sha256Of(in, &out.size);
  if (digest != expected->second)
    return fail("cache entry " + key + ": " + fileName + " does not match its SHA-256 (corrupt)");
  out.sha256 = *digest;
  in.clear();
  in.seekg(0);
  return out;
}

void FieldCache::drop(const std::string& key) {
  {
    std::lock_guard lock(mutex_);
    keys_.erase(key);
    entries_.erase(key);
    verified_.erase(key);
  }
  const fs::path trash = dir_ / ".trash" / (key + "-" + randomTag());
  std::error_code ec;
  fs::create_directories(trash.parent_path(), ec);
  fs::rename(entryDir(key), trash, ec);
  removeQuietly(trash);
}

}  // namespace aof::server
