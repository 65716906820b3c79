#include "gl/context.h"

#include <cstring>

#include "base/error.h"

namespace aof::gl {

std::optional<Backend> parseBackend(std::string_view s) {
  if (s == "auto") return Backend::Auto;
  if (s == "egl") return Backend::Egl;
  if (s == "osmesa") return Backend::OSMesa;
  return std::nullopt;
}

std::string_view toString(Backend b) {
  switch (b) {
    case Backend::Auto:
      return "auto";
    case Backend::Egl:
      return "egl";
    case Backend::OSMesa:
      return "osmesa";
  }
  return "auto";
}

void Context::finishSetup(Backend backend, const std::string& platform, const ProcLoader& loader) {
  backend_ = backend;
  api_ = loadApi(loader, platform);
  const char* version = reinterpret_cast<const char*>(api_.GetString(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(api_.GetString(GL_RENDERER));
  description_ =
      platform + ": " + (version ? version : "?") + " (" + (renderer ? renderer : "?") + ")";
}

bool Context::hasExtension(std::string_view name) const {
  GLint n = 0;
  api_.GetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i) {
    const char* e =
        reinterpret_cast<const char*>(api_.GetStringi(GL_EXTENSIONS, static_cast<GLuint>(i)));
    if (e && name == e) return true;
  }
  return false;
}

std::unique_ptr<Context> createContext(Backend backend) {
  if (backend == Backend::Egl) return createEglContext();
  if (backend == Backend::OSMesa) return createOSMesaContext();
  std::string tried;
  try {
    return createEglContext();
  } catch (const std::exception& e) {
    tried = std::string("EGL: ") + e.what();
  }
  try {
    return createOSMesaContext();
  } catch (const std::exception& e) {
    tried += std::string("; OSMesa: ") + e.what();
  }
  throw Error("no headless OpenGL context could be created (tried " + tried + ")");
}

}  // namespace aof::gl
