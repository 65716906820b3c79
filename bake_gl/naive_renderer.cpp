#include "bake_gl/naive_renderer.h"

#include <cmath>
#include <numbers>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "bake_gl/coverage_program.h"
#include "bake_gl/cubemap.h"
#include "bake_gl/depth_range.h"
#include "base/error.h"
#include "gl/objects.h"

namespace aof::bake {
namespace {

class NaiveRenderer final : public ConeRenderer {
 public:
  NaiveRenderer(gl::Context& ctx, const TriangleMesh& object, int cube)
      : gl_(ctx.api()), n_(cube), table_(cube), bounds_(object.bounds()) {
    origin_ = bounds_.center();
    program_ = buildCoverageProgram(ctx, "cube_coverage.vert");
    uViewProjection_ = gl_.GetUniformLocation(program_.id(), "faceViewProjection");
    uEye_ = gl_.GetUniformLocation(program_.id(), "eye");
    uInverseFar_ = gl_.GetUniformLocation(program_.id(), "inverseFar");

    // Positions relative to the bounds' centre keep float precision at any world scale.
    std::vector<glm::vec3> local(object.positions.size());
    for (size_t i = 0; i < local.size(); ++i)
      local[i] = glm::vec3(glm::dvec3(object.positions[i]) - origin_);
    vao_ = gl::VertexArray(gl_);
    vertices_ = gl::Buffer(gl_);
    indices_ = gl::Buffer(gl_);
    gl_.BindVertexArray(vao_.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, vertices_.id());
    gl_.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(local.size() * sizeof(glm::vec3)),
                   local.data(), GL_STATIC_DRAW);
    gl_.EnableVertexAttribArray(0);
    gl_.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.id());
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(object.indices.size() * sizeof(uint32_t)),
                   object.indices.data(), GL_STATIC_DRAW);
    indexCount_ = static_cast<GLsizei>(object.indices.size());

    color_ = gl::Renderbuffer(gl_);
    depth_ = gl::Renderbuffer(gl_);
    fbo_ = gl::Framebuffer(gl_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, color_.id());
    gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, 6 * n_, n_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, depth_.id());
    gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, 6 * n_, n_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_.id());
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.id());
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("naive bake: the cubemap framebuffer is incomplete");
    pixels_.resize(static_cast<size_t>(6) * n_ * n_ * 4);
    gl::checkError(gl_, "naive bake setup");
  }

  void render(std::span<const glm::dvec3> centres, std::span<ConeSums> out) override {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl_.UseProgram(program_.id());
    gl_.BindVertexArray(vao_.id());
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LESS);
    gl_.Disable(GL_CULL_FACE);
    gl_.FrontFace(GL_CCW);
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
    for (size_t v = 0; v < centres.size(); ++v) {
      const glm::dvec3 eye = centres[v] - origin_;
      const DepthRange range = depthRangeFor(bounds_, centres[v]);
      const glm::mat4 projection =
          glm::perspective(static_cast<float>(std::numbers::pi / 2), 1.0f,
                           static_cast<float>(range.nearPlane), static_cast<float>(range.farPlane));
      gl_.Uniform3f(uEye_, static_cast<float>(eye.x), static_cast<float>(eye.y),
                    static_cast<float>(eye.z));
      gl_.Uniform1f(uInverseFar_, static_cast<float>(1.0 / range.farPlane));
      gl_.Viewport(0, 0, 6 * n_, n_);
      gl_.ClearColor(0, 0, 0, 0);
      gl_.ClearDepthf(1.0f);
      gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
      for (int f = 0; f < 6; ++f) {
        const CubeFace& face = cubeFaces()[f];
        const glm::mat4 view =
            glm::lookAt(glm::vec3(0), glm::vec3(face.forward), glm::vec3(face.up));
        const glm::mat4 vp = projection * view;
        gl_.Viewport(f * n_, 0, n_, n_);
        gl_.UniformMatrix4fv(uViewProjection_, 1, GL_FALSE, glm::value_ptr(vp));
        gl_.DrawElements(GL_TRIANGLES, indexCount_, GL_UNSIGNED_INT, nullptr);
      }
      gl_.ReadPixels(0, 0, 6 * n_, n_, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
      out[v] = reduce();
    }
    gl::checkError(gl_, "naive bake");
  }

 private:
  ConeSums reduce() const {
    ConeSums s;
    const size_t rowBytes = static_cast<size_t>(6) * n_ * 4;
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < n_; ++j)
        for (int i = 0; i < n_; ++i) {
          const uint8_t code = pixels_[j * rowBytes + (static_cast<size_t>(f) * n_ + i) * 4];
          if (code == 0) continue;
          const double w = table_.solidAngle(i, j);
          s.weightedDirection += w * table_.direction(f, i, j);
          s.covered += w;
          if (code < 192) s.backFacing += w;
        }
    return s;
  }

  const gl::Api& gl_;
  int n_;
  CubemapTable table_;
  Box bounds_;
  glm::dvec3 origin_;
  gl::Program program_;
  GLint uViewProjection_ = -1, uEye_ = -1, uInverseFar_ = -1;
  gl::VertexArray vao_;
  gl::Buffer vertices_, indices_;
  GLsizei indexCount_ = 0;
  gl::Renderbuffer color_, depth_;
  gl::Framebuffer fbo_;
  std::vector<uint8_t> pixels_;
};

}  // namespace

std::unique_ptr<ConeRenderer> makeNaiveRenderer(gl::Context& ctx, const TriangleMesh& object,
                                                int cube) {
  return std::make_unique<NaiveRenderer>(ctx, object, cube);
}

}  // namespace aof::bake
