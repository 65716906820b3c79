#include "server/gltf_uris.h"

#include <cctype>
#include <cstdint>
#include <cstring>

#include <nlohmann/json.hpp>

#include "base/error.h"

namespace aof::server {
namespace {

uint32_t readU32(const std::byte* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // GLB is little-endian, as is every machine this runs on
}

std::string_view jsonText(std::span<const std::byte> bytes, const std::string& where) {
  const auto* data = reinterpret_cast<const char*>(bytes.data());
  if (bytes.size() < 4 || std::memcmp(data, "glTF", 4) != 0) return {data, bytes.size()};
  if (bytes.size() < 20) throw Error(where + ": malformed GLB: truncated header");
  const uint32_t chunkLength = readU32(bytes.data() + 12);
  const uint32_t chunkType = readU32(bytes.data() + 16);
  if (chunkType != 0x4E4F534Au) throw Error(where + ": malformed GLB: the first chunk is not JSON");
  if (chunkLength > bytes.size() - 20)
    throw Error(where + ": malformed GLB: the JSON chunk runs past the end");
  return {data + 20, chunkLength};
}

std::string percentDecoded(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace

std::vector<ExternalUri> externalUris(std::span<const std::byte> bytes, const std::string& where) {
  const nlohmann::json doc = nlohmann::json::parse(jsonText(bytes, where), nullptr, false);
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
