#include "base/gltf_container.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>

#include "base/error.h"

namespace aof {
namespace {

uint32_t readLe32(const std::byte* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}

constexpr uint32_t kGlbMagic = 0x46546C67u, kJsonChunk = 0x4E4F534Au, kBinChunk = 0x004E4942u;

}  // namespace

GltfChunks gltfChunks(std::span<const std::byte> bytes, const std::string& where) {
  const auto* text = reinterpret_cast<const char*>(bytes.data());
  if (bytes.size() < 4 || std::memcmp(text, "glTF", 4) != 0) return {{text, bytes.size()}, {}};
  auto bad = [&](const char* why) { throw Error(where + ": malformed GLB: " + why); };
  if (bytes.size() < 20) bad("truncated header");
  // The header's length bounds the chunks; a file longer than it is read no further.
  const size_t length = std::min<size_t>(readLe32(&bytes[8]), bytes.size());
  if (length < 20) bad("truncated header");
  const size_t jsonLength = readLe32(&bytes[12]);
  if (readLe32(&bytes[16]) != kJsonChunk) bad("the first chunk is not JSON");
  if (jsonLength > length - 20) bad("the JSON chunk runs past the end");
  GltfChunks chunks{{text + 20, jsonLength}, {}};
  const size_t next = 20 + (jsonLength + 3) / 4 * 4;
  if (next <= length && length - next >= 8 && readLe32(&bytes[next + 4]) == kBinChunk) {
    const size_t binLength = readLe32(&bytes[next]);
    if (binLength > length - next - 8) bad("the BIN chunk runs past the end");
    chunks.bin = bytes.subspan(next + 8, binLength);
    chunks.hasBin = true;
  }
  return chunks;
}

bool listsExtension(const nlohmann::json& doc, std::string_view extension) {
  for (const char* key : {"extensionsUsed", "extensionsRequired"})
    if (doc.contains(key) && doc[key].is_array())
      for (const nlohmann::json& e : doc[key])
        if (e.is_string() && e.get<std::string_view>() == extension) return true;
  return false;
}

void unlistExtension(nlohmann::json& doc, std::string_view extension) {
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!doc.contains(key) || !doc[key].is_array()) continue;
    nlohmann::json kept = nlohmann::json::array();
    for (const nlohmann::json& e : doc[key])
      if (!(e.is_string() && e.get<std::string_view>() == extension)) kept.push_back(e);
    if (kept.empty())
      doc.erase(key);
    else
      doc[key] = kept;
  }
}

size_t jsonNestingDepth(std::string_view json) {
  size_t depth = 0, deepest = 0;
  bool inString = false;
  for (size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (inString) {
      if (c == '\\')
        ++i;  // the escaped character
      else if (c == '"')
        inString = false;
    } else if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

std::vector<unsigned char> glbFile(std::string json, std::span<const unsigned char> bin,
                                   const std::string& where) {
  while (json.size() % 4 != 0) json.push_back(' ');
  const size_t binLength = (bin.size() + 3) / 4 * 4;
  const size_t total = 12 + 8 + json.size() + 8 + binLength;
  if (total > std::numeric_limits<uint32_t>::max())
    throw Error(where + ": decodes to more than 4 GiB");
  std::vector<unsigned char> glb;
  glb.reserve(total);
  auto le32 = [&](size_t v) {
    for (int k = 0; k < 4; ++k) glb.push_back(static_cast<unsigned char>(v >> (8 * k)));
  };
  le32(kGlbMagic);
  le32(2);
  le32(total);
  le32(json.size());
  le32(kJsonChunk);
  glb.insert(glb.end(), json.begin(), json.end());
  le32(binLength);
  le32(kBinChunk);
  glb.insert(glb.end(), bin.begin(), bin.end());
  glb.resize(total, 0);
  return glb;
}

std::string percentDecoded(std::string_view uri) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2])));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  return out;
}

}  // namespace aof
