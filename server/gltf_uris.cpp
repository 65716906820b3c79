#include "server/gltf_uris.h"

#include <cstring>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/gltf_container.h"

namespace aof::server {

std::vector<ExternalUri> externalUris(std::span<const std::byte> bytes, const std::string& where) {
  const nlohmann::json doc = nlohmann::json::parse(gltfChunks(bytes, where).json, nullptr, false);
  if (doc.is_discarded() || !doc.is_object())
    throw Error(where + ": malformed glTF: its JSON cannot be parsed");
  std::vector<ExternalUri> uris;
  for (const char* array : {"buffers", "images"}) {
    auto it = doc.find(array);
    if (it == doc.end() || !it->is_array()) continue;
    for (size_t i = 0; i < it->size(); ++i) {
      const nlohmann::json& item = (*it)[i];
      if (!item.is_object() || !item.contains("uri")) continue;
      const std::string what = std::string(array, std::strlen(array) - 1) + " " + std::to_string(i);
      if (!item["uri"].is_string())
        throw Error(where + ": malformed glTF: " + what + " has a non-string uri");
      const std::string uri = item["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      uris.push_back({what, percentDecoded(uri)});
    }
  }
  return uris;
}

}  // namespace aof::server
