// EXT_meshopt_compression (KhronosGroup/glTF, extensions/2.0/Vendor/EXT_meshopt_compression),
// the buffer-view compression gltfpack -c writes: each compressed bufferView's bytes are
// decoded with meshoptimizer's own decoders (attributes, triangles, indices; the octahedral,
// quaternion and exponential filters), and the file is rewritten as a GLB whose binary chunk
// holds every bufferView uncompressed, so that the glTF reader proper sees a plain file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace aof {

// Reads an external buffer file into `out`; false, with the reason appended to `err`, when it
// cannot (the scene loader's safe reader).
using BufferFileReader =
    std::function<bool(std::vector<unsigned char>* out, std::string* err, const std::string&)>;

// `bytes` (a .gltf's text or a .glb) decoded as above, or nullopt when the file does not use
// the extension. External buffer URIs resolve against `baseDir`. Every rule of the extension
// that the decoders depend on is checked; a broken file is an Error naming `displayName` and
// the bufferView.
std::optional<std::vector<unsigned char>> decodeMeshoptCompression(
    std::span<const std::byte> bytes, const std::string& displayName,
    const std::filesystem::path& baseDir, const BufferFileReader& readFile);

// The file rewritten as above whether or not it uses the extension: a GLB whose every
// bufferView reads buffer 0, its binary chunk (what gltf_draco.h decodes), and the bytes of
// the file and its buffers.
struct SingleBufferGlb {
  std::vector<unsigned char> glb;
  size_t sourceBytes = 0;
};
SingleBufferGlb singleBufferGlb(std::span<const std::byte> bytes, const std::string& displayName,
                                const std::filesystem::path& baseDir,
                                const BufferFileReader& readFile);

}  // namespace aof
