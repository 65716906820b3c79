#include "server/cached_field.h"

#include <cstring>

#include "base/error.h"

namespace aof::server {

using nlohmann::json;

json CachedField::toJson() const {
  return {{"key", key},
          {"files", files},
          {"sha256", sha256},
          {"sizes", sizes},
          {"settings", settings},
          {"geometry_sha256", geometryHash},
          {"triangles", triangles},
          {"bake_seconds", bakeSeconds}};
}

CachedField CachedField::fromJson(const json& j) {
  try {
    CachedField f;
    f.key = j.at("key").get<std::string>();
    f.files = j.at("files").get<std::map<std::string, std::string>>();
    f.sha256 = j.at("sha256").get<std::map<std::string, std::string>>();
    f.sizes = j.at("sizes").get<std::map<std::string, uint64_t>>();
    f.settings = j.at("settings");
    f.geometryHash = j.at("geometry_sha256").get<std::string>();
    f.triangles = j.at("triangles").get<size_t>();
    f.bakeSeconds = j.at("bake_seconds").get<double>();
    for (const auto& [role, name] : f.files)
      if (!f.sha256.count(name) || !f.sizes.count(name))
        throw Error("file '" + name + "' has no hash or size");
    return f;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("not a cached field record (") + e.what() + ")");
  }
}

std::string placedFileName(const std::string& cachedName, const std::string& stem) {
  const size_t n = std::strlen(kCachedStem);
  return cachedName.compare(0, n, kCachedStem) == 0 ? stem + cachedName.substr(n)
                                                    : stem + "." + cachedName;
}

ManifestEntry placeField(const CachedField& field, const Placement& where) {
  ManifestEntry e;
  e.kind = "field";
  e.node = where.node;
  e.nodeIndex = where.nodeIndex;
  e.world = where.world;
  for (const auto& [role, name] : field.files) {
    const std::string placed = placedFileName(name, where.stem);
    e.files[role] = placed;
    e.sha256[placed] = field.sha256.at(name);
  }
  e.settings = field.settings;
  e.geometryHash = field.geometryHash;
  e.triangles = field.triangles;
  e.bakeSeconds = field.bakeSeconds;
  return e;
}

json matrixJson(const glm::dmat4& m) {
  json a = json::array();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) a.push_back(m[c][r]);
  return a;
}

glm::dmat4 matrixFromJson(const json& j) {
  if (!j.is_array() || j.size() != 16) throw Error("a transform must have 16 numbers");
  glm::dmat4 m;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[c][r] = j.at(c * 4 + r).get<double>();
  return m;
}

}  // namespace aof::server
