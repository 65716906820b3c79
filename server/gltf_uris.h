// The files a glTF document would make the loader read: its buffers' and images' URIs that
// are not embedded data: URIs.  The server checks them before a scene is loaded.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace aof::server {

struct ExternalUri {
  std::string what;  // "buffer 0", "image 3"
  std::string uri;   // percent-decoded
};

// `bytes` is a GLB or a glTF JSON file; throws aof::Error (naming `where`) when its JSON
// cannot be read.
std::vector<ExternalUri> externalUris(std::span<const std::byte> bytes, const std::string& where);

}  // namespace aof::server
