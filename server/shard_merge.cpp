#include "server/shard_merge.h"

#include <fstream>
#include <map>
#include <set>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"
#include "base/manifest.h"

namespace aof::server {
namespace fs = std::filesystem;

namespace {

struct ShardDir {
  fs::path dir;
  Manifest manifest;
  int index = 0, count = 0;
  std::vector<std::string> objects;
  std::string plan;  // shardJson's "plan"
};

ShardDir readShard(const fs::path& dir) {
  ShardDir s;
  s.dir = dir;
  const fs::path file = dir / "manifest.json";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir.string() + ": not a directory");
  if (!fs::exists(file, ec))
    throw Error(dir.string() + ": no manifest.json (the shard is missing or did not finish)");
  s.manifest = Manifest::read(file);
  const nlohmann::json& sh =
      s.manifest.settings.contains("shard") ? s.manifest.settings["shard"] : nlohmann::json();
  try {
    s.index = sh.at("index").get<int>();
    s.count = sh.at("count").get<int>();
    s.objects = sh.at("objects").get<std::vector<std::string>>();
  } catch (const std::exception&) {
    throw Error(dir.string() + ": not a shard's output (bake it with --shard K/N)");
  }
  try {
    s.plan = sh.at("plan").get<std::string>();
  } catch (const std::exception&) {
    throw Error(dir.string() +
                ": its manifest records no plan of the whole bake (baked by an older aofield?); "
                "bake every shard with this version");
  }
  if (s.count < 1 || s.index < 1 || s.index > s.count)
    throw Error(dir.string() + ": its shard number is out of range");
  return s;
}

std::string label(const ShardDir& s) {
  return s.dir.string() + " (shard " + std::to_string(s.index) + "/" + std::to_string(s.count) +
         ")";
}

nlohmann::json comparableSettings(nlohmann::json settings) {
  settings.erase("shard");
  settings.erase("gl_context");
  return settings;
}

std::string readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw Error(p.string() + ": cannot be read");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(p.string() + ": read error");
  return bytes;
}

}  // namespace

MergeSummary mergeShards(const std::vector<fs::path>& dirs, const fs::path& out) {
  if (dirs.empty()) throw Error("--merge needs at least one shard directory");
  std::vector<ShardDir> shards;
  for (const fs::path& d : dirs) shards.push_back(readShard(d));
  std::error_code ec;
  for (const ShardDir& s : shards)
    if (fs::exists(out, ec) && fs::equivalent(s.dir, out, ec))
      throw Error("-o " + out.string() +
                  " is one of the shard directories; merge into a new directory");

  const ShardDir& first = shards.front();
  std::map<int, const ShardDir*> byIndex;
  for (const ShardDir& s : shards) {
    if (s.count != first.count)
      throw Error("conflicting shards: " + label(first) + " and " + label(s) +
                  " split the bake differently");
    if (s.manifest.inputHash != first.manifest.inputHash)
      throw Error("conflicting shards: " + label(first) + " and " + label(s) +
                  " were baked from different scenes (" + first.manifest.inputFile + " vs " +
                  s.manifest.inputFile + ")");
    if (comparableSettings(s.manifest.settings) != comparableSettings(first.manifest.settings) ||
        s.objects != first.objects)
      throw Error("conflicting shards: " + label(first) + " and " + label(s) +
                  " were baked with different settings");
    if (s.plan != first.plan)
      throw Error("conflicting shards: " + label(first) + " and " + label(s) +
                  " were baked with different settings for their objects (--res, --cube, "
                  "--padding or the decal options)");
    if (auto [it, fresh] = byIndex.emplace(s.index, &s); !fresh)
      throw Error("conflicting shards: " + it->second->dir.string() + " and " + s.dir.string() +
                  " are both shard " + std::to_string(s.index) + "/" + std::to_string(s.count));
  }
  std::string missing;
  for (int k = 1; k <= first.count; ++k)
    if (!byIndex.count(k))
      missing +=
          (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(first.count);
  if (!missing.empty()) throw Error("incomplete set of shards: missing shard " + missing);

  std::map<std::string, std::pair<const ShardDir*, const ManifestEntry*>> byNode;
  std::set<std::string> fileNames;
  const std::set<std::string> expected(first.objects.begin(), first.objects.end());
  for (const ShardDir& s : shards)
    for (const ManifestEntry& e : s.manifest.entries) {
      if (!expected.count(e.node))
        throw Error(label(s) + ": node '" + e.node + "' is not part of the bake");
      if (auto [it, fresh] = byNode.emplace(e.node, std::make_pair(&s, &e)); !fresh)
        throw Error("conflicting shards: node '" + e.node + "' is in both " +
                    label(*it->second.first) + " and " + label(s));
      for (const auto& [role, name] : e.files)
        if (!fileNames.insert(name).second)
          throw Error("conflicting shards: two objects write " + name);
    }
  for (const std::string& node : first.objects)
    if (!byNode.count(node))
      throw Error("incomplete set of shards: node '" + node + "' is in none of them");

  // Every file is read and checked before anything is written.
  std::vector<std::pair<std::string, std::string>> files;  // name, bytes
  Manifest merged;
  merged.toolVersion = first.manifest.toolVersion;
  merged.inputFile = first.manifest.inputFile;
  merged.inputHash = first.manifest.inputHash;
  merged.settings = first.manifest.settings;
  merged.settings.erase("shard");
  std::string contexts;
  std::set<std::string> seenContexts;
  for (const ShardDir& s : shards) {
    const std::string c = s.manifest.settings.value("gl_context", std::string());
    if (!c.empty() && seenContexts.insert(c).second)
      contexts += (contexts.empty() ? "" : " | ") + c;
  }
  merged.settings["gl_context"] = contexts;
  for (const std::string& node : first.objects) {
    const auto& [shard, entry] = byNode.at(node);
    for (const auto& [role, name] : entry->files) {
      std::string bytes = readBytes(shard->dir / name);
      auto expectedHash = entry->sha256.find(name);
      if (expectedHash == entry->sha256.end())
        throw Error(label(*shard) + ": " + name + " has no SHA-256 in the manifest");
      if (sha256Hex(std::as_bytes(std::span(bytes.data(), bytes.size()))) != expectedHash->second)
        throw Error(label(*shard) + ": " + name +
                    " does not match its SHA-256 (corrupt or partly written)");
      files.emplace_back(name, std::move(bytes));
    }
    merged.entries.push_back(*entry);
  }

  StagedDirectory staged(out);
  staged.fill([&] {
    for (const auto& [name, bytes] : files)
      writeFileAtomically(staged.staging() / name, std::string_view(bytes));
    merged.write(staged.staging() / "manifest.json");
  });
  staged.commit("manifest.json");
  return {shards.size(), merged.entries.size(), files.size()};
}

}  // namespace aof::server
