// The GL apply: per field, its box's back faces are drawn over the G-buffer (back faces
// cover the box's footprint whether or not the camera is inside it, and lie behind every
// G-buffer point inside the box, so the near plane never clips them; the far plane is at
// infinity).  The fragment shader repeats the reference steps; blending multiplies 1 - o
// into a float AO target.
#include <cmath>
#include <string>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "apply/engine.h"
#include "apply/field_eval.h"
#include "base/error.h"
#include "gl/objects.h"
#include "gl/program.h"

namespace aof::apply {
namespace {

constexpr int kMaskWidth = 4096;
constexpr GLenum kCompressedRgbaDxt5 = 0x83F3;  // GL_COMPRESSED_RGBA_S3TC_DXT5_EXT

struct FieldResources {  // a field's or decal's texture and self mask
  gl::Texture volume, mask;
};

class GlEngine final : public Engine {
 public:
  explicit GlEngine(gl::Context& ctx) : gl_(ctx.api()) {
    if (ctx.isGles() && !ctx.hasExtension("GL_EXT_float_blend"))
      throw Error("gl engine: the context cannot blend float render targets (GL_EXT_float_blend)");
    for (int fmt = 0; fmt < 2; ++fmt) {
      programs_[fmt] =
          gl::buildProgram(ctx, {.vertex = "apply_field.vert", .fragment = "apply_field.frag"},
                           {std::string("FIELD_FLOAT ") + (fmt ? "1" : "0"),
                            "SHORTEST_AXIS " + gl::glslFloat(kShortestAxis)});
      decalPrograms_[fmt] =
          gl::buildProgram(ctx, {.vertex = "apply_field.vert", .fragment = "apply_decal.frag"},
                           {std::string("DECAL_FLOAT ") + (fmt ? "1" : "0")});
    }
    // DXT5 blocks go to GL as they are stored where the context can sample them.
    dxt5_ = ctx.hasExtension("GL_EXT_texture_compression_s3tc") ||
            ctx.hasExtension("GL_ANGLE_texture_compression_dxt5");
  }
  std::string_view name() const override { return "gl"; }

  void prepare(const GBuffer& g, const FieldSet& fields, const ApplySettings& s) override {
    gbuffer_ = &g;
    fields_ = &fields;
    settings_ = s;
    const int w = g.width(), h = g.height();
    // G-buffer textures in GL row order (row 0 = the image's bottom row).
    std::vector<float> nd(static_cast<size_t>(w) * h * 4);
    std::vector<uint32_t> ids(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t src = g.index(x, y), dst = static_cast<size_t>(h - 1 - y) * w + x;
        for (int c = 0; c < 3; ++c) nd[dst * 4 + c] = g.normal[src][c];
        nd[dst * 4 + 3] = std::isfinite(g.depth[src]) ? g.depth[src] : 3.4e38f;
        ids[dst] = g.objectId[src];
      }
    normalDepth_ = gl::Texture(gl_);
    gl_.BindTexture(GL_TEXTURE_2D, normalDepth_.id());
    gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, w, h);
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
    gl_.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RGBA, GL_FLOAT, nd.data());
    objectIds_ = gl::Texture(gl_);
    gl_.BindTexture(GL_TEXTURE_2D, objectIds_.id());
    gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_R32UI, w, h);
    gl_.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_INT, ids.data());

    target_ = gl::Texture(gl_);
    gl_.BindTexture(GL_TEXTURE_2D, target_.id());
    gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, w, h);
    fbo_ = gl::Framebuffer(gl_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target_.id(), 0);
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("gl engine: the AO framebuffer is incomplete");

    resources_.clear();
    std::vector<glm::vec4> clip;
    const glm::dvec3 eye = g.camera.eye();
    glm::dmat4 rotation = g.camera.worldToCamera();
    rotation[3] = glm::dvec4(0, 0, 0, 1);
    const glm::dmat4 viewProjection =
        glm::infinitePerspective(g.camera.yfov, g.camera.aspect(), 1e-3) * rotation;
    for (const FieldInstance& f : fields.fields) {
      FieldResources r{gl::Texture(gl_), gl::Texture(gl_)};
      gl_.BindTexture(GL_TEXTURE_3D, r.volume.id());
      if (f.format == FieldFormat::Rgba8) {
        gl_.TexStorage3D(GL_TEXTURE_3D, 1, GL_RGBA8, f.res.x, f.res.y, f.res.z);
        gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
        std::vector<uint8_t> packed(static_cast<size_t>(f.res.x) * f.res.y * f.res.z * 4);
        for (int z = 0; z < f.res.z; ++z)
          for (int y = 0; y < f.res.y; ++y)
            std::copy_n(f.rgba8.texel(0, y, z), f.res.x * 4,
                        packed.data() + ((static_cast<size_t>(z) * f.res.y + y) * f.res.x) * 4);
        gl_.TexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, f.res.x, f.res.y, f.res.z, GL_RGBA,
                          GL_UNSIGNED_BYTE, packed.data());
      } else {
        gl_.TexStorage3D(GL_TEXTURE_3D, 1, GL_RGBA32F, f.res.x, f.res.y, f.res.z);
        gl_.TexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, f.res.x, f.res.y, f.res.z, GL_RGBA, GL_FLOAT,
                          f.voxels.data());
      }
      uploadMask(r.mask, f.isSelf);
      resources_.push_back(std::move(r));
      appendBox(f.box, f.worldFromObject, eye, viewProjection, clip);
    }
    decalResources_.clear();
    for (const DecalInstance& d : fields.decals) {
      FieldResources r{gl::Texture(gl_), gl::Texture(gl_)};
      gl_.BindTexture(GL_TEXTURE_2D, r.volume.id());
      if (d.format == FieldFormat::Float) {
        gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, d.res.x, d.res.y);
        gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
        gl_.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, d.res.x, d.res.y, GL_RGBA, GL_FLOAT,
                          d.layers.data());
      } else if (dxt5_) {
        gl_.CompressedTexImage2D(GL_TEXTURE_2D, 0, kCompressedRgbaDxt5, d.res.x, d.res.y, 0,
                                 static_cast<GLsizei>(d.dxt5.blocks.size()), d.dxt5.blocks.data());
        gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
      } else {
        gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, d.res.x, d.res.y);
        gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 4);
        gl_.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, d.res.x, d.res.y, GL_RGBA, GL_UNSIGNED_BYTE,
                          d.texels.data());
      }
      uploadMask(r.mask, d.isSelf);
      decalResources_.push_back(std::move(r));
      appendBox(Box{{0.0, 0.0, -kDecalBelow}, {1.0, 1.0, 1.0}}, d.worldFromDecal, eye,
                viewProjection, clip);
    }
    boxes_ = gl::Buffer(gl_);
    vao_ = gl::VertexArray(gl_);
    gl_.BindVertexArray(vao_.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, boxes_.id());
    gl_.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(clip.size() * sizeof(glm::vec4)),
                   clip.data(), GL_STATIC_DRAW);
    gl_.EnableVertexAttribArray(0);
    gl_.VertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(glm::vec4), nullptr);
    gl::checkError(gl_, "gl engine prepare");
  }

  using Engine::run;
  void run(AoImage& out) override {
    const GBuffer& g = *gbuffer_;
    const int w = g.width(), h = g.height();
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl_.Viewport(0, 0, w, h);
    const GLfloat one[4] = {1, 1, 1, 1};
    gl_.ClearBufferfv(GL_COLOR, 0, one);
    gl_.Disable(GL_DEPTH_TEST);
    gl_.Enable(GL_BLEND);
    gl_.BlendEquation(GL_FUNC_ADD);
    gl_.BlendFunc(GL_ZERO, GL_SRC_COLOR);  // dst = dst * (1 - o)
    gl_.Enable(GL_CULL_FACE);
    gl_.BindVertexArray(vao_.id());
    const glm::dmat4& cameraToWorld = g.camera.cameraToWorld;
    for (size_t k = 0; k < fields_->fields.size(); ++k) {
      const FieldInstance& f = fields_->fields[k];
      const gl::Program& program = programs_[f.format == FieldFormat::Float ? 1 : 0];
      const GLuint p = program.id();
      useProgram(p, resources_[k], "field", GL_TEXTURE_3D);
      const glm::mat4 objectFromCamera(f.objectFromWorld * cameraToWorld);
      gl_.UniformMatrix4fv(gl_.GetUniformLocation(p, "objectFromCamera"), 1, GL_FALSE,
                           glm::value_ptr(objectFromCamera));
      const glm::vec3 lo(f.box.min), hi(f.box.max), voxel(f.voxelSize());
      gl_.Uniform3f(gl_.GetUniformLocation(p, "boxMin"), lo.x, lo.y, lo.z);
      gl_.Uniform3f(gl_.GetUniformLocation(p, "boxMax"), hi.x, hi.y, hi.z);
      gl_.Uniform3f(gl_.GetUniformLocation(p, "voxelSize"), voxel.x, voxel.y, voxel.z);
      gl_.Uniform3i(gl_.GetUniformLocation(p, "res"), f.res.x, f.res.y, f.res.z);
      glm::dmat3 toVoxel = glm::dmat3(f.objectFromWorld);
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) toVoxel[c][r] /= f.voxelSize()[r];
      const glm::mat3 normalToVoxel(toVoxel), axisToWorld(glm::dmat3(f.worldFromObject));
      gl_.UniformMatrix3fv(gl_.GetUniformLocation(p, "normalToVoxel"), 1, GL_FALSE,
                           glm::value_ptr(normalToVoxel));
      gl_.UniformMatrix3fv(gl_.GetUniformLocation(p, "axisToWorld"), 1, GL_FALSE,
                           glm::value_ptr(axisToWorld));
      gl_.Uniform1f(gl_.GetUniformLocation(p, "normalOffset"),
                    static_cast<float>(settings_.normalOffset));
      gl_.Uniform1i(gl_.GetUniformLocation(p, "offsetAll"),
                    settings_.offsetScope == OffsetScope::All ? 1 : 0);
      gl_.Uniform1i(gl_.GetUniformLocation(p, "model"),
                    settings_.model == OcclusionModel::Cone ? 0 : 1);
      // A mirroring transform turns the box inside out: cull the other side.
      gl_.CullFace(glm::determinant(glm::dmat3(f.worldFromObject)) < 0 ? GL_BACK : GL_FRONT);
      gl_.DrawArrays(GL_TRIANGLES, static_cast<GLint>(36 * k), 36);
    }
    for (size_t k = 0; k < fields_->decals.size(); ++k) {
      const DecalInstance& d = fields_->decals[k];
      const GLuint p = decalPrograms_[d.format == FieldFormat::Float ? 1 : 0].id();
      useProgram(p, decalResources_[k], "decal", GL_TEXTURE_2D);
      const glm::mat4 decalFromCamera(d.decalFromWorld * cameraToWorld);
      gl_.UniformMatrix4fv(gl_.GetUniformLocation(p, "decalFromCamera"), 1, GL_FALSE,
                           glm::value_ptr(decalFromCamera));
      gl_.Uniform2i(gl_.GetUniformLocation(p, "res"), d.res.x, d.res.y);
      const glm::vec3 normal(d.planeNormal);
      gl_.Uniform3f(gl_.GetUniformLocation(p, "planeNormal"), normal.x, normal.y, normal.z);
      gl_.Uniform1f(gl_.GetUniformLocation(p, "below"), static_cast<float>(kDecalBelow));
      gl_.Uniform1i(gl_.GetUniformLocation(p, "onSelf"), settings_.decalOnSelf ? 1 : 0);
      gl_.CullFace(glm::determinant(glm::dmat3(d.worldFromDecal)) < 0 ? GL_BACK : GL_FRONT);
      gl_.DrawArrays(GL_TRIANGLES, static_cast<GLint>(36 * (fields_->fields.size() + k)), 36);
    }
    gl_.Disable(GL_BLEND);
    gl_.Disable(GL_CULL_FACE);
    std::vector<float>& rgba = readBack_;
    rgba.resize(static_cast<size_t>(w) * h * 4);
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl_.ReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rgba.data());
    gl::checkError(gl_, "gl engine apply");
    out.width = w;
    out.height = h;
    out.ao.assign(g.pixels(), 1.0f);
    out.valid.assign(g.pixels(), 0.0f);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = g.index(x, y);
        glm::dvec3 n;
        if (!receiverAt(g, i, &n)) continue;
        out.ao[i] = rgba[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
        out.valid[i] = 1.0f;
      }
    out.stdErr.clear();
  }

 private:
  void bindTexture(GLuint program, const char* name, int unit, GLenum target, GLuint texture) {
    gl_.ActiveTexture(GL_TEXTURE0 + unit);
    gl_.BindTexture(target, texture);
    // Everything is read with texelFetch; integer textures are incomplete unless NEAREST.
    gl_.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl_.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl_.Uniform1i(gl_.GetUniformLocation(program, name), unit);
  }

  // The program with what every deferred pass reads: the G-buffer, the self mask, the
  // object's texture (unit 3), the image geometry.
  void useProgram(GLuint p, const FieldResources& r, const char* textureName,
                  GLenum textureTarget) {
    const GBuffer& g = *gbuffer_;
    gl_.UseProgram(p);
    bindTexture(p, "normalDepth", 0, GL_TEXTURE_2D, normalDepth_.id());
    bindTexture(p, "objectIds", 1, GL_TEXTURE_2D, objectIds_.id());
    bindTexture(p, "selfMask", 2, GL_TEXTURE_2D, r.mask.id());
    bindTexture(p, textureName, 3, textureTarget, r.volume.id());
    gl_.Uniform1i(gl_.GetUniformLocation(p, "selfMaskWidth"), kMaskWidth);
    gl_.Uniform2f(gl_.GetUniformLocation(p, "imageSize"), static_cast<float>(g.width()),
                  static_cast<float>(g.height()));
    gl_.Uniform1f(gl_.GetUniformLocation(p, "tanHalfFov"),
                  static_cast<float>(std::tan(0.5 * g.camera.yfov)));
  }

  void uploadMask(const gl::Texture& texture, const std::vector<uint8_t>& isSelf) {
    const int maskH = std::max(static_cast<int>((isSelf.size() + kMaskWidth - 1) / kMaskWidth), 1);
    std::vector<uint8_t> mask(static_cast<size_t>(kMaskWidth) * maskH, 0);
    std::copy(isSelf.begin(), isSelf.end(), mask.begin());
    gl_.BindTexture(GL_TEXTURE_2D, texture.id());
    gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_R8UI, kMaskWidth, maskH);
    gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl_.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, kMaskWidth, maskH, GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                      mask.data());
  }

  // The box's 12 triangles, counter-clockwise seen from outside, in clip space.
  static void appendBox(const Box& box, const glm::dmat4& worldFromBox, const glm::dvec3& eye,
                        const glm::dmat4& viewProjection, std::vector<glm::vec4>& out) {
    static const int kFaces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    glm::dvec4 corner[8];
    for (int i = 0; i < 8; ++i) {
      const glm::dvec3 c{(i & 1) ? box.max.x : box.min.x, (i & 2) ? box.max.y : box.min.y,
                         (i & 4) ? box.max.z : box.min.z};
      const glm::dvec3 world = glm::dvec3(worldFromBox * glm::dvec4(c, 1.0)) - eye;
      corner[i] = viewProjection * glm::dvec4(world, 1.0);
    }
    for (const auto& q : kFaces)
      for (int t : {0, 1, 2, 0, 2, 3}) out.push_back(glm::vec4(corner[q[t]]));
  }

  const gl::Api& gl_;
  gl::Program programs_[2], decalPrograms_[2];
  bool dxt5_ = false;
  const GBuffer* gbuffer_ = nullptr;
  const FieldSet* fields_ = nullptr;
  ApplySettings settings_;
  gl::Texture normalDepth_, objectIds_, target_;
  gl::Framebuffer fbo_;
  gl::Buffer boxes_;
  gl::VertexArray vao_;
  std::vector<FieldResources> resources_, decalResources_;
  std::vector<float> readBack_;  // the RGBA float target, kept from run to run
};

}  // namespace

std::unique_ptr<Engine> makeGlEngine(gl::Context& ctx) {
  return std::make_unique<GlEngine>(ctx);
}

}  // namespace aof::apply
