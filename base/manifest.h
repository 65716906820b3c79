// manifest.json: what a bake wrote, for whom, with which settings (docs/formats.md).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace aof {

struct ManifestEntry {
  std::string kind;  // "field" or "decal"
  std::string node;  // node name in the scene
  int nodeIndex = -1;
  glm::dmat4 world{1.0};  // the node's world transform at bake time
  std::map<std::string, std::string>
      files;  // role -> file name in the directory ("exr", "runtime")
  std::map<std::string, std::string> sha256;  // file name -> SHA-256 of its bytes
  nlohmann::json settings;                    // res, cube, padding, box, boundary, method, ...
  std::string geometryHash;                   // SHA-256 of the object-space geometry
  size_t triangles = 0;
  double bakeSeconds = 0.0;
};

struct Manifest {
  std::string toolVersion;
  std::string inputFile;
  std::string inputHash;
  nlohmann::json settings;  // the bake's global settings
  std::vector<ManifestEntry> entries;

  const ManifestEntry* find(const std::string& node, const std::string& kind) const;
  nlohmann::json toJson() const;
  static Manifest fromJson(const nlohmann::json& j, const std::string& where);
  static Manifest read(const std::filesystem::path& path);  // throws aof::Error
  void write(const std::filesystem::path& path) const;      // atomically
};

std::string toolVersion();

}  // namespace aof
