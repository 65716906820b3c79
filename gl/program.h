// Shader programs from the GLSL sources in shaders/, compiled into the binary.  One source
// serves both backends: a preamble supplies the version line (#version 320 es or
// #version 450 core), precision and extension lines, and the caller's #defines.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "gl/context.h"
#include "gl/objects.h"

namespace aof::gl {

std::string_view shaderSource(std::string_view fileName);  // throws aof::Error when unknown

struct ShaderStages {
  std::string_view vertex{}, fragment{}, compute{};  // file names in shaders/, empty = absent
};

Program buildProgram(const Context& ctx, const ShaderStages& stages,
                     const std::vector<std::string>& defines = {});

// A GLSL float literal (with its exponent) that reads back as exactly float(x): for a define
// that carries a C++ constant into a shader.
std::string glslFloat(double x);

}  // namespace aof::gl
