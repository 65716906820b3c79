// The G-buffer `aofield gbuffer` writes and the apply engines and truth read: per pixel the
// view depth, the world-space normal and the node index, with the camera that made it.
// EXR layout in docs/formats.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "base/camera.h"

namespace aof {

inline constexpr uint32_t kBackground = 0xFFFFFFFFu;
inline constexpr int kGBufferVersion = 1;
// The largest image (in pixels) the EXR readers accept: 8192 x 4096.
inline constexpr int64_t kMaxExrPixels = int64_t{1} << 25;
// The largest buffer of one chunk (a block of scan lines, or a tile) that OpenEXR may allocate
// before it reads a pixel: 64 MiB, 25 times a 8192-wide G-buffer's (5 channels, 16 lines).
inline constexpr int64_t kMaxExrChunkBytes = int64_t{64} << 20;

// Checks an EXR file's header before OpenEXR reads it: throws aof::Error when an attribute
// claims more bytes than the file holds (OpenEXR would allocate what it claims: a 700-byte
// file made it allocate gigabytes, found by tests/fuzz/fuzz_field_exr) or when the data window
// is empty or larger than kMaxExrPixels, or when OpenEXR would allocate from the header alone a
// chunk buffer over kMaxExrChunkBytes or an offset table longer than the file (a fuzzer found a
// 969-byte file whose 4M-wide data window cost a 1.3 GB line buffer).  Every EXR reader of the
// project calls it.
void checkExrHeader(const std::filesystem::path& path);

struct GBuffer {
  Camera camera;
  std::string sceneHash;           // SHA-256 of the scene it was rendered from
  std::vector<float> depth;        // view depth (distance along -Z), +inf on background
  std::vector<glm::vec3> normal;   // world space, unit, facing the camera; 0 on background
  std::vector<uint32_t> objectId;  // glTF node index of the drawn mesh, kBackground if none

  int width() const { return camera.width; }
  int height() const { return camera.height; }
  size_t pixels() const { return static_cast<size_t>(camera.width) * camera.height; }
  size_t index(int x, int y) const { return static_cast<size_t>(y) * camera.width + x; }
  bool isBackground(size_t i) const {
    return objectId[i] == kBackground || !std::isfinite(depth[i]);
  }
  glm::dvec3 worldPoint(int x, int y) const { return camera.worldPoint(x, y, depth[index(x, y)]); }

  void write(const std::filesystem::path& path) const;     // atomically
  static GBuffer read(const std::filesystem::path& path);  // throws aof::Error
};

// An AO image: what apply and truth write.  Background pixels hold AO = 1 and valid = 0.
struct AoImage {
  int width = 0, height = 0;
  std::vector<float> ao;
  std::vector<float> valid;   // 1 where a surface was seen
  std::vector<float> stdErr;  // truth only: per-pixel standard error, else empty

  void write(const std::filesystem::path& path) const;     // EXR: channels AO, valid (and AOStdErr)
  void writePng(const std::filesystem::path& path) const;  // 8-bit grey
  static AoImage read(const std::filesystem::path& path);  // needs channel AO; valid optional
};

}  // namespace aof
