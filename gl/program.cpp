#include "gl/program.h"

#include <cstdio>

#include "base/error.h"
#include "gl/embedded_files.h"

namespace aof::gl {
namespace {

std::string preamble(const Context& ctx, GLenum stage, const std::vector<std::string>& defines) {
  std::string p;
  if (ctx.isGles()) {
    p = "#version 320 es\n";
    if (stage == GL_VERTEX_SHADER) p += "#extension GL_EXT_clip_cull_distance : enable\n";
    p += "precision highp float;\nprecision highp int;\nprecision highp sampler3D;\n"
         "precision highp usampler2D;\nprecision highp isampler2D;\nprecision highp usampler3D;\n";
    p += "#define AOF_GLES 1\n";
  } else {
    p = "#version 450 core\n#define AOF_GLES 0\n";
  }
  for (const std::string& d : defines) p += "#define " + d + "\n";
  p += "#line 1\n";
  return p;
}

// Splices `#include "name"` lines with the embedded file of that name (one level deep is
// all the shaders need; an include inside an include is expanded too).
std::string expandIncludes(std::string_view text, int depth = 0) {
  if (depth > 4) throw Error("shader includes nest too deeply");
  std::string out;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    if (line.rfind("#include \"", 0) == 0) {
      const size_t close = line.find('"', 10);
      if (close == std::string_view::npos)
        throw Error("malformed shader include: " + std::string(line));
      out += expandIncludes(shaderSource(line.substr(10, close - 10)), depth + 1);
      out += "\n";
    } else {
      out += line;
      out += '\n';
    }
    pos = end + 1;
  }
  return out;
}

GLuint compile(const Context& ctx, GLenum stage, std::string_view file,
               const std::vector<std::string>& defines) {
  const Api& gl = ctx.api();
  const std::string source = preamble(ctx, stage, defines) + expandIncludes(shaderSource(file));
  const GLuint shader = gl.CreateShader(stage);
  const char* text = source.c_str();
  gl.ShaderSource(shader, 1, &text, nullptr);
  gl.CompileShader(shader);
  GLint ok = 0;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    gl.GetShaderInfoLog(shader, sizeof log, nullptr, log);
    gl.DeleteShader(shader);
    throw Error("shader " + std::string(file) + " does not compile: " + log);
  }
  return shader;
}

}  // namespace

std::string_view shaderSource(std::string_view fileName) {
  for (const EmbeddedFile& f : embeddedFiles())
    if (f.name == fileName) return f.text;
  throw Error("no embedded shader named " + std::string(fileName));
}

Program buildProgram(const Context& ctx, const ShaderStages& stages,
                     const std::vector<std::string>& defines) {
  const Api& gl = ctx.api();
  Program program(gl);
  std::vector<GLuint> shaders;
  if (!stages.vertex.empty())
    shaders.push_back(compile(ctx, GL_VERTEX_SHADER, stages.vertex, defines));
  if (!stages.fragment.empty())
    shaders.push_back(compile(ctx, GL_FRAGMENT_SHADER, stages.fragment, defines));
  if (!stages.compute.empty())
    shaders.push_back(compile(ctx, GL_COMPUTE_SHADER, stages.compute, defines));
  for (GLuint s : shaders) gl.AttachShader(program.id(), s);
  gl.LinkProgram(program.id());
  for (GLuint s : shaders) gl.DeleteShader(s);
  GLint ok = 0;
  gl.GetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    gl.GetProgramInfoLog(program.id(), sizeof log, nullptr, log);
    throw Error("shader program (" + std::string(stages.vertex) + std::string(stages.compute) +
                ") does not link: " + log);
  }
  return program;
}

std::string glslFloat(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9e", static_cast<float>(x));
  return b;
}

}  // namespace aof::gl
