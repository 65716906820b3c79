#include "bake_gl/decal_heightfield.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"
#include "gl/objects.h"
#include "gl/program.h"

namespace aof::bake {

HeightField renderHeightField(gl::Context& ctx, const TriangleMesh& world, const DecalFrame& frame,
                              glm::ivec2 res) {
  const gl::Api& gl = ctx.api();
  const glm::dmat4 decalFromWorld = glm::inverse(frame.objectFromDecal());
  std::vector<glm::vec3> decal(world.positions.size());
  double wLo = std::numeric_limits<double>::infinity(), wHi = -wLo;
  for (size_t i = 0; i < decal.size(); ++i) {
    const glm::dvec3 q =
        glm::dvec3(decalFromWorld * glm::dvec4(glm::dvec3(world.positions[i]), 1.0));
    decal[i] = glm::vec3(q);
    wLo = std::min(wLo, q.z);
    wHi = std::max(wHi, q.z);
  }
  // A little room so the extreme surfaces are not clipped by the near and far planes.
  const double pad = std::max(1e-3, 1e-3 * (wHi - wLo));
  wLo -= pad, wHi += pad;

  gl::Program program =
      gl::buildProgram(ctx, {.vertex = "decal_height.vert", .fragment = "decal_height.frag"});
  gl::VertexArray vao(gl);
  gl::Buffer vertices(gl), indices(gl);
  gl.BindVertexArray(vao.id());
  gl.BindBuffer(GL_ARRAY_BUFFER, vertices.id());
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(decal.size() * sizeof(glm::vec3)),
                decal.data(), GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices.id());
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                static_cast<GLsizeiptr>(world.indices.size() * sizeof(uint32_t)),
                world.indices.data(), GL_STATIC_DRAW);

  gl::Renderbuffer color(gl), depth(gl);
  gl::Framebuffer fbo(gl);
  gl.BindRenderbuffer(GL_RENDERBUFFER, color.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, res.x, res.y);
  gl.BindRenderbuffer(GL_RENDERBUFFER, depth.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, res.x, res.y);
  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color.id());
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth.id());
  if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("decal bake: the height-field framebuffer is incomplete");
  gl.UseProgram(program.id());
  gl.Uniform2f(gl.GetUniformLocation(program.id(), "depthRange"), static_cast<float>(wLo),
               static_cast<float>(wHi));
  gl.Viewport(0, 0, res.x, res.y);
  gl.Enable(GL_DEPTH_TEST);
  gl.Disable(GL_CULL_FACE);  // both sides: open meshes and inverted winding still have surfaces
  gl.Disable(GL_BLEND);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 4);

  HeightField h;
  h.res = res;
  const size_t n = static_cast<size_t>(res.x) * res.y;
  h.top.assign(n, 0.0f);
  h.bottom.assign(n, 0.0f);
  h.covered.assign(n, 0);
  std::vector<float> pixels(n * 4);
  for (int pass = 0; pass < 2; ++pass) {
    const bool front = pass == 0;  // front: the highest surface; back: the lowest
    gl.DepthFunc(front ? GL_GREATER : GL_LESS);
    gl.ClearDepthf(front ? 0.0f : 1.0f);
    gl.ClearColor(0, 0, 0, 0);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(world.indices.size()), GL_UNSIGNED_INT,
                    nullptr);
    gl.ReadPixels(0, 0, res.x, res.y, GL_RGBA, GL_FLOAT, pixels.data());
    for (size_t i = 0; i < n; ++i) {
      if (pixels[i * 4 + 1] < 0.5f) continue;
      (front ? h.top : h.bottom)[i] = pixels[i * 4];
      h.covered[i] = 1;
    }
  }
  gl::checkError(gl, "decal height field");
  for (size_t i = 0; i < n; ++i)
    if (h.covered[i] && h.bottom[i] > h.top[i]) std::swap(h.bottom[i], h.top[i]);
  return h;
}

}  // namespace aof::bake
