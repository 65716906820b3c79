#include "gl/api.h"

#include <cstdio>

#include "base/error.h"

namespace aof::gl {

Api loadApi(const ProcLoader& load, const std::string& backendName) {
  Api api;
#define AOF_GL_LOAD(type, name)                        \
  api.name = reinterpret_cast<type>(load("gl" #name)); \
  if (!api.name) throw Error(backendName + ": the GL implementation lacks gl" #name);
  AOF_GL_FUNCTIONS(AOF_GL_LOAD)
#undef AOF_GL_LOAD
  return api;
}

void checkError(const Api& gl, const char* what) {
  const GLenum e = gl.GetError();
  if (e != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", e);
    throw Error(std::string("OpenGL error ") + code + " in " + what);
  }
}

}  // namespace aof::gl
