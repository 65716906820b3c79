// A baked field as the cache keeps it (files named after the role, not the node) and how it
// is placed into a bake's output: renamed after the node's file stem, with the node's
// transform, giving the same manifest entry a local bake writes.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "base/manifest.h"

namespace aof::server {

inline constexpr const char* kCachedStem = "field";

struct CachedField {
  std::string key;  // bakeKey(): geometry + settings + format version + bake revision
  std::map<std::string, std::string> files;   // role -> file name ("exr" -> "field.aofield.exr")
  std::map<std::string, std::string> sha256;  // file name -> SHA-256 of its bytes
  std::map<std::string, uint64_t> sizes;      // file name -> bytes
  nlohmann::json settings;                    // the manifest entry's settings
  std::string geometryHash;
  size_t triangles = 0;
  double bakeSeconds = 0.0;

  nlohmann::json toJson() const;
  static CachedField fromJson(const nlohmann::json& j);  // throws aof::Error
};

struct Placement {
  std::string node;
  int nodeIndex = -1;
  std::string stem;
  glm::dmat4 world{1.0};
};

// "field.aofield.exr" placed at stem "Car" -> "Car.aofield.exr".
std::string placedFileName(const std::string& cachedName, const std::string& stem);
ManifestEntry placeField(const CachedField& field, const Placement& where);

nlohmann::json matrixJson(const glm::dmat4& m);  // 16 numbers, column-major, as in manifest.json
glm::dmat4 matrixFromJson(const nlohmann::json& j);

}  // namespace aof::server
