// Headless OpenGL contexts behind one interface: EGL on Mesa's surfaceless platform (or the
// device platform) with OpenGL ES 3.x, and OSMesa with OpenGL 4.5/3.3 core.  The context is
// made current on the creating thread; everything renders to framebuffer objects.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "gl/api.h"

namespace aof::gl {

enum class Backend { Auto, Egl, OSMesa };
std::optional<Backend> parseBackend(std::string_view s);
std::string_view toString(Backend b);

class Context {
 public:
  virtual ~Context() = default;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const Api& api() const { return api_; }
  Backend backend() const { return backend_; }
  bool isGles() const { return backend_ == Backend::Egl; }
  // "EGL surfaceless: OpenGL ES 3.2 Mesa 22.3.6 (llvmpipe ...)".
  const std::string& description() const { return description_; }
  bool hasExtension(std::string_view name) const;
  // Binds the context to the calling thread (a context is used by one thread at a time).
  virtual void makeCurrent() = 0;

 protected:
  Context() = default;
  void finishSetup(Backend backend, const std::string& platform, const ProcLoader& loader);

 private:
  Api api_;
  Backend backend_ = Backend::Egl;
  std::string description_;
};

std::unique_ptr<Context> createEglContext();     // throws aof::Error saying why
std::unique_ptr<Context> createOSMesaContext();  // throws aof::Error saying why
// Auto tries EGL first, then OSMesa; when nothing works, one error names each attempt.
std::unique_ptr<Context> createContext(Backend backend);

}  // namespace aof::gl
