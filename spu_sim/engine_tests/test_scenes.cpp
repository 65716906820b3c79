#include "spu_sim/engine_tests/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>

#include "bake_gl/bake_scene.h"
#include "base/camera.h"
#include "gbuffer/gbuffer_renderer.h"
#include "gl/context.h"

namespace aof::spu::test {
namespace {

gl::Context& context() {
  static std::unique_ptr<gl::Context> ctx = gl::createContext(gl::Backend::Egl);
  ctx->makeCurrent();
  return *ctx;
}

}  // namespace

const BakedScene& bakedScene(const std::string& name) {
  static std::map<std::string, std::unique_ptr<BakedScene>> cache;
  auto& slot = cache[name];
  if (!slot) {
    const std::string path = AOFIELD_SOURCE_DIR "/scenes/" + name + "/" + name + ".gltf";
    slot = std::make_unique<BakedScene>(BakedScene{
        Scene::load(path), std::filesystem::temp_directory_path() / ("aof_spu_engine_" + name)});
    bake::BakeOptions o;
    o.outDir = slot->fields;
    o.res = name == "street" ? glm::ivec3(8) : glm::ivec3(12);
    o.cube = name == "street" ? 8 : 16;
    o.backend = gl::Backend::Egl;
    o.method = bake::Method::Raycast;  // a second per process: every test process bakes its scenes
    context();
    bake::bakeScene(slot->scene, o);
  }
  return *slot;
}

std::string defaultCamera(const std::string& name) {
  return name == "street" ? "StreetView" : "0";
}

GBuffer renderGBuffer(const BakedScene& baked, const std::string& camera, int width, int height) {
  return aof::renderGBuffer(context(), baked.scene,
                            resolveCamera(baked.scene, camera, width, height));
}

AoImage referenceAo(const GBuffer& g, const apply::FieldSet& fields,
                    const apply::ApplySettings& s) {
  auto reference = apply::makeReferenceEngine();
  reference->prepare(g, fields, s);
  return reference->run();
}

void expectOverflowNaming(SpuEngine& engine, std::initializer_list<const char*> parts) {
  try {
    engine.run();
    ADD_FAILURE() << "expected LocalStoreOverflow";
  } catch (const LocalStoreOverflow& e) {
    const std::string message = e.what();
    for (const char* part : parts)
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
  }
}

Difference difference(const AoImage& a, const AoImage& b) {
  Difference d;
  for (std::size_t i = 0; i < a.ao.size(); ++i) {
    if ((a.valid[i] > 0.5f) != (b.valid[i] > 0.5f)) {
      ++d.maskMismatches;
      continue;
    }
    if (a.valid[i] < 0.5f) continue;
    ++d.compared;
    d.worst = std::max(d.worst, static_cast<double>(std::abs(a.ao[i] - b.ao[i])));
  }
  return d;
}

}  // namespace aof::spu::test

namespace aof::spu::test {

apply::FieldInstance sphereConeField(const Scene& scene, const std::string& node, const Box& box,
                                     glm::ivec3 res, const glm::dvec3& centre, double radius) {
  apply::FieldInstance f;
  f.node = node;
  f.nodeIndex = scene.findNode(node);
  f.worldFromObject = scene.nodes()[f.nodeIndex].world;
  f.objectFromWorld = glm::inverse(f.worldFromObject);
  f.box = box;
  f.res = res;
  FieldVolume v;
  v.res = res;
  v.box = box;
  v.voxels.resize(v.voxelCount());
  const glm::dvec3 objectCentre = glm::dvec3(f.objectFromWorld * glm::dvec4(centre, 1.0));
  for (int z = 0; z < res.z; ++z)
    for (int y = 0; y < res.y; ++y)
      for (int x = 0; x < res.x; ++x) {
        const glm::dvec3 d = objectCentre - v.voxelCenter(x, y, z);
        const double dist = glm::length(d);
        const bool shell =
            x == 0 || y == 0 || z == 0 || x == res.x - 1 || y == res.y - 1 || z == res.z - 1;
        const double sinT = std::min(1.0, radius / std::max(dist, 1e-9));
        const double A = shell ? 0.0 : 1.0 - std::sqrt(1.0 - sinT * sinT);
        const glm::dvec3 axis = dist > 1e-9 ? d / dist : glm::dvec3(0, 1, 0);
        v.voxels[v.index(x, y, z)] = glm::vec4(glm::vec3(axis), static_cast<float>(A));
      }
  f.rgba8 = toRuntime(v);
  f.bytes = f.rgba8.texels.size();
  f.isSelf.assign(scene.nodes().size(), 0);
  for (std::size_t i = 0; i < scene.nodes().size(); ++i)
    f.isSelf[i] = scene.isInObject(static_cast<int>(i), f.nodeIndex);
  return f;
}

}  // namespace aof::spu::test
