// RAII owners of GL object names.  Each keeps the Api it was made with and deletes its name
// when destroyed; they must be destroyed while their context is current on the thread.
#pragma once

#include <utility>

#include "gl/api.h"

namespace aof::gl {

template <class Traits>
class Object {
 public:
  Object() = default;
  explicit Object(const Api& gl) : gl_(&gl) { Traits::create(gl, &id_); }
  ~Object() { reset(); }
  Object(Object&& o) noexcept : gl_(o.gl_), id_(std::exchange(o.id_, 0)) {}
  Object& operator=(Object&& o) noexcept {
    if (this != &o) {
      reset();
      gl_ = o.gl_;
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;

  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_ && gl_) Traits::destroy(*gl_, id_);
    id_ = 0;
  }

 private:
  const Api* gl_ = nullptr;
  GLuint id_ = 0;
};

struct BufferTraits {
  static void create(const Api& gl, GLuint* id) { gl.GenBuffers(1, id); }
  static void destroy(const Api& gl, GLuint id) { gl.DeleteBuffers(1, &id); }
};
struct TextureTraits {
  static void create(const Api& gl, GLuint* id) { gl.GenTextures(1, id); }
  static void destroy(const Api& gl, GLuint id) { gl.DeleteTextures(1, &id); }
};
struct FramebufferTraits {
  static void create(const Api& gl, GLuint* id) { gl.GenFramebuffers(1, id); }
  static void destroy(const Api& gl, GLuint id) { gl.DeleteFramebuffers(1, &id); }
};
struct RenderbufferTraits {
  static void create(const Api& gl, GLuint* id) { gl.GenRenderbuffers(1, id); }
  static void destroy(const Api& gl, GLuint id) { gl.DeleteRenderbuffers(1, &id); }
};
struct VertexArrayTraits {
  static void create(const Api& gl, GLuint* id) { gl.GenVertexArrays(1, id); }
  static void destroy(const Api& gl, GLuint id) { gl.DeleteVertexArrays(1, &id); }
};
struct ProgramTraits {
  static void create(const Api& gl, GLuint* id) { *id = gl.CreateProgram(); }
  static void destroy(const Api& gl, GLuint id) { gl.DeleteProgram(id); }
};

using Buffer = Object<BufferTraits>;
using Texture = Object<TextureTraits>;
using Framebuffer = Object<FramebufferTraits>;
using Renderbuffer = Object<RenderbufferTraits>;
using VertexArray = Object<VertexArrayTraits>;
using Program = Object<ProgramTraits>;

}  // namespace aof::gl
