// Files compiled into the binary at build time (cmake/EmbedFiles.cmake): the GLSL shaders.
#pragma once

#include <span>
#include <string_view>

namespace aof::gl {

struct EmbeddedFile {
  std::string_view name;
  std::string_view text;
};
std::span<const EmbeddedFile> embeddedFiles();

}  // namespace aof::gl
