#include "base/manifest.h"

#include <fstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aof {

using nlohmann::json;

std::string toolVersion() {
  return AOFIELD_VERSION;
}

const ManifestEntry* Manifest::find(const std::string& node, const std::string& kind) const {
  for (const ManifestEntry& e : entries)
    if (e.node == node && e.kind == kind) return &e;
  return nullptr;
}

json Manifest::toJson() const {
  json j;
  j["tool"] = "aofield";
  j["tool_version"] = toolVersion;
  j["format_version"] = 1;
  j["input"] = {{"file", inputFile}, {"sha256", inputHash}};
  j["settings"] = settings;
  json list = json::array();
  for (const ManifestEntry& e : entries) {
    json m = json::array();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m.push_back(e.world[c][r]);
    list.push_back({{"kind", e.kind},
                    {"node", e.node},
                    {"node_index", e.nodeIndex},
                    {"world_transform", m},
                    {"files", e.files},
                    {"sha256", e.sha256},
                    {"settings", e.settings},
                    {"geometry_sha256", e.geometryHash},
                    {"triangles", e.triangles},
                    {"bake_seconds", e.bakeSeconds}});
  }
  j["objects"] = list;
  return j;
}

Manifest Manifest::fromJson(const json& j, const std::string& where) {
  try {
    Manifest m;
    m.toolVersion = j.at("tool_version").get<std::string>();
    m.inputFile = j.at("input").at("file").get<std::string>();
    m.inputHash = j.at("input").at("sha256").get<std::string>();
    m.settings = j.value("settings", json::object());
    for (const json& o : j.at("objects")) {
      ManifestEntry e;
      e.kind = o.at("kind").get<std::string>();
      e.node = o.at("node").get<std::string>();
      e.nodeIndex = o.at("node_index").get<int>();
      const json& w = o.at("world_transform");
      if (w.size() != 16) throw Error(where + ": world_transform must have 16 numbers");
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) e.world[c][r] = w.at(c * 4 + r).get<double>();
      e.files = o.at("files").get<std::map<std::string, std::string>>();
      e.sha256 = o.value("sha256", std::map<std::string, std::string>{});
      e.settings = o.value("settings", json::object());
      e.geometryHash = o.value("geometry_sha256", std::string());
      e.triangles = o.value("triangles", size_t{0});
      e.bakeSeconds = o.value("bake_seconds", 0.0);
      m.entries.push_back(std::move(e));
    }
    return m;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(where + ": not a valid aofield manifest (" + e.what() + ")");
  }
}

Manifest Manifest::read(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open manifest");
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded()) throw Error(path.string() + ": manifest is not valid JSON");
  return fromJson(j, path.string());
}

void Manifest::write(const std::filesystem::path& path) const {
  writeFileAtomically(path, toJson().dump(2) + "\n");
}

}  // namespace aof
