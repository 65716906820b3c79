// KHR_draco_mesh_compression (KhronosGroup/glTF, extensions/2.0/Khronos/
// KHR_draco_mesh_compression): each compressed primitive's bitstream is decoded with Google's
// Draco library, and its attributes and triangles are written back as plain accessors (float
// attributes, uint32 indices) so that the glTF reader proper sees an uncompressed file.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace aof {

// `glb` decoded as above, or nullopt when the file does not use the extension. `glb` must be
// a GLB whose every bufferView reads buffer 0, its binary chunk (gltf_meshopt.h's
// singleBufferGlb); `sourceBytes`, the bytes of the file and its buffers it came from, bounds
// what may be decoded (1024 times them plus 16 MiB, at most 2 GiB). A broken file is an Error
// naming `displayName`, the mesh and primitive.
std::optional<std::vector<unsigned char>> decodeDracoCompression(std::span<const unsigned char> glb,
                                                                 size_t sourceBytes,
                                                                 const std::string& displayName);

}  // namespace aof
