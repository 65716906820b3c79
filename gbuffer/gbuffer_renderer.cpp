#include "gbuffer/gbuffer_renderer.h"

#include <cmath>
#include <limits>

#include <glm/gtc/type_ptr.hpp>

#include "base/error.h"
#include "gl/objects.h"
#include "gl/program.h"

namespace aof {

GBuffer renderGBuffer(gl::Context& ctx, const Scene& scene, const Camera& camera) {
  const gl::Api& gl = ctx.api();
  std::vector<int> nodeOfTriangle;
  const TriangleMesh world = scene.worldGeometry(&nodeOfTriangle);
  const int w = camera.width, h = camera.height;

  GBuffer g;
  g.camera = camera;
  g.sceneHash = scene.contentHash();
  g.depth.assign(g.pixels(), std::numeric_limits<float>::infinity());
  g.normal.assign(g.pixels(), glm::vec3(0));
  g.objectId.assign(g.pixels(), kBackground);
  if (world.empty()) return g;

  // Vertices relative to the eye, one copy per triangle corner so each carries its node.
  const glm::dvec3 eye = camera.eye();
  std::vector<glm::vec3> positions, normals;
  std::vector<uint32_t> nodes;
  positions.reserve(world.indices.size());
  double farthest = 0.0;
  for (size_t k = 0; k < world.indices.size(); ++k) {
    const uint32_t v = world.indices[k];
    const glm::dvec3 rel = glm::dvec3(world.positions[v]) - eye;
    farthest = std::max(farthest, glm::length(rel));
    positions.push_back(glm::vec3(rel));
    normals.push_back(world.normals.empty() ? glm::vec3(0) : world.normals[v]);
    nodes.push_back(static_cast<uint32_t>(nodeOfTriangle[k / 3]));
  }
  const double farPlane = farthest * 1.01 + 1e-9;
  const double nearPlane = farPlane * 1e-5;
  const glm::dmat4 worldToCamera = camera.worldToCamera();
  glm::dmat4 rotation = worldToCamera;
  rotation[3] = glm::dvec4(0, 0, 0, 1);
  const glm::mat4 viewProjection = glm::mat4(camera.projection(nearPlane, farPlane) * rotation);
  const glm::mat3 rot3 = glm::mat3(glm::dmat3(worldToCamera));

  gl::Program program =
      gl::buildProgram(ctx, {.vertex = "gbuffer.vert", .fragment = "gbuffer.frag"});
  gl::VertexArray vao(gl);
  gl::Buffer vbo[3] = {gl::Buffer(gl), gl::Buffer(gl), gl::Buffer(gl)};
  gl.BindVertexArray(vao.id());
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo[0].id());
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(positions.size() * 12), positions.data(),
                GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo[1].id());
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(normals.size() * 12), normals.data(),
                GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(1);
  gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo[2].id());
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(nodes.size() * 4), nodes.data(),
                GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(2);
  gl.VertexAttribIPointer(2, 1, GL_UNSIGNED_INT, 4, nullptr);

  gl::Texture color(gl), ids(gl);
  gl::Renderbuffer depth(gl);
  gl.BindTexture(GL_TEXTURE_2D, color.id());
  gl.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, w, h);
  gl.BindTexture(GL_TEXTURE_2D, ids.id());
  gl.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32UI, w, h);
  gl.BindRenderbuffer(GL_RENDERBUFFER, depth.id());
  gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
  gl::Framebuffer fbo(gl);
  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
  gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color.id(), 0);
  gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, ids.id(), 0);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth.id());
  const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  gl.DrawBuffers(2, buffers);
  if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("gbuffer: the framebuffer is incomplete");

  const float inf = std::numeric_limits<float>::infinity();
  const GLfloat clearNormalDepth[4] = {0, 0, 0, inf};
  const GLuint clearId[4] = {kBackground, 0, 0, 0};
  gl.Viewport(0, 0, w, h);
  gl.ClearBufferfv(GL_COLOR, 0, clearNormalDepth);
  gl.ClearBufferuiv(GL_COLOR, 1, clearId);
  gl.ClearDepthf(1.0f);
  gl.Clear(GL_DEPTH_BUFFER_BIT);
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.Disable(GL_CULL_FACE);
  gl.Disable(GL_BLEND);
  gl.UseProgram(program.id());
  gl.UniformMatrix4fv(gl.GetUniformLocation(program.id(), "viewProjection"), 1, GL_FALSE,
                      glm::value_ptr(viewProjection));
  gl.UniformMatrix3fv(gl.GetUniformLocation(program.id(), "worldToCameraRotation"), 1, GL_FALSE,
                      glm::value_ptr(rot3));
  gl.Uniform1f(gl.GetUniformLocation(program.id(), "inverseFar"),
               static_cast<float>(1.0 / farPlane));
  gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(positions.size()));

  std::vector<float> nd(static_cast<size_t>(w) * h * 4);
  std::vector<uint32_t> idv(static_cast<size_t>(w) * h * 4);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 4);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, nd.data());
  gl.ReadBuffer(GL_COLOR_ATTACHMENT1);
  gl.ReadPixels(0, 0, w, h, GL_RGBA_INTEGER, GL_UNSIGNED_INT, idv.data());
  gl::checkError(gl, "gbuffer render");
  for (int row = 0; row < h; ++row)
    for (int x = 0; x < w; ++x) {
      const size_t src = (static_cast<size_t>(h - 1 - row) * w + x) * 4;  // GL rows are bottom-up
      const size_t dst = g.index(x, row);
      g.objectId[dst] = idv[src];
      if (idv[src] == kBackground) continue;
      g.normal[dst] = {nd[src], nd[src + 1], nd[src + 2]};
      g.depth[dst] = nd[src + 3];
    }
  return g;
}

}  // namespace aof
