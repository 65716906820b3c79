// The server's content-addressed store of baked fields: DIR/<k0k1>/<key>/ holds the field
// files and entry.json (their hashes and the bake's settings).  An entry appears whole or not
// at all (written in a staging directory, then renamed), and its files are checked against
// their SHA-256 before they are used: a corrupt or incomplete entry is dropped, never served.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "bake_gl/bake_scene.h"
#include "server/cached_field.h"

namespace aof::server {

class FieldCache {
 public:
  // Creates the directory, clears what a crash left in staging, and indexes the entries.
  explicit FieldCache(std::filesystem::path dir);

  size_t size() const;
  // Why a lookup found no usable entry where the key was known: `dropped`, the entry was
  // corrupt or incomplete and is gone; otherwise its files could not be opened just now for
  // want of file handles (EMFILE, ENFILE), which says nothing about the entry: it is kept.
  struct Miss {
    std::string why;
    bool dropped = false;
  };
  // The entry, verified (a file's hash is checked again whenever its size, inode or mtime
  // changed); nullopt if absent or, with `miss` filled in, unusable.
  std::optional<CachedField> lookup(const std::string& key, Miss* miss = nullptr);
  // Writes `baked` as the entry for `key` and returns it; an existing entry wins.
  CachedField store(const std::string& key, const Scene& scene, const bake::BakedObject& baked,
                    const bake::BakeOptions& options);
  // One file of an entry, opened and checked against its hash, its stream rewound for the
  // reader (so that the bytes served are those of the file checked, even if the entry is
  // dropped meanwhile); nullopt after dropping a corrupt or missing entry.
  struct VerifiedFile {
    std::shared_ptr<std::ifstream> stream;
    uintmax_t size = 0;
    std::string sha256;
  };
  std::optional<VerifiedFile> openVerified(const std::string& key, const std::string& fileName,
                                           std::string* problem = nullptr);
  void drop(const std::string& key);

 private:
  struct FileState {
    uintmax_t size = 0;
    uintmax_t inode = 0;
    long long mtimeNs = 0;
    bool operator==(const FileState&) const = default;
  };
  std::filesystem::path entryDir(const std::string& key) const;
  std::optional<FileState> fileState(const std::filesystem::path& p) const;
  std::optional<CachedField> readEntry(const std::string& key, Miss* miss) const;

  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  std::set<std::string> keys_;
  std::map<std::string, CachedField> entries_;  // entry.json, once read
  std::map<std::string, std::map<std::string, FileState>>
      verified_;  // key -> file -> state when hashed
};

bool isBakeKey(const std::string& s);  // 64 lower-case hex digits

}  // namespace aof::server
