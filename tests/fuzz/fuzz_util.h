// Shared by the libFuzzer targets: the readers that take a path get the input through a
// per-process temporary file (OpenEXR's InputFile wants a path or an IStream; the project's
// readers take paths, and a file keeps the target exercising the exact code users run).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace aof::fuzz {

inline const std::string& tempPath(const char* tag) {
  static const std::string path = [&] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/aofield-fuzz-" + tag + "-" +
           std::to_string(getpid()) + ".exr";
  }();
  return path;
}

inline const std::string& writeTemp(const char* tag, const uint8_t* data, size_t size) {
  const std::string& path = tempPath(tag);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace aof::fuzz
