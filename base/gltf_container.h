// What a glTF file holds before its JSON is read: a GLB's JSON and binary chunks (or a .gltf's
// text), and the percent-decoding of the URIs that name its external files.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace aof {

struct GltfChunks {
  std::string_view json;           // the whole file when it is not a GLB
  std::span<const std::byte> bin;  // a GLB's BIN chunk
  bool hasBin = false;
};

// Throws aof::Error naming `where` when a GLB's header or chunks run past its end.
GltfChunks gltfChunks(std::span<const std::byte> bytes, const std::string& where);

// Whether the document names `extension` in extensionsUsed or extensionsRequired.
bool listsExtension(const nlohmann::json& doc, std::string_view extension);
// Removes `extension` from both lists (and a list it leaves empty): what a decoder does once
// the file no longer needs it.
void unlistExtension(nlohmann::json& doc, std::string_view extension);

// The deepest nesting of arrays and objects in JSON text (strings skipped), found without
// parsing it: copying or printing a parsed document recurses once per level.
size_t jsonNestingDepth(std::string_view json);

// A GLB holding `json` and `bin` (each padded to 4 bytes, with spaces and zeros); throws
// aof::Error naming `where` when it would pass the format's 4 GiB.
std::vector<unsigned char> glbFile(std::string json, std::span<const unsigned char> bin,
                                   const std::string& where);

// RFC 3986 percent-decoding, as a URI names a file.
std::string percentDecoded(std::string_view uri);

}  // namespace aof
