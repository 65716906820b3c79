// EXT_mesh_gpu_instancing through Scene::loadFromMemory: each instance's T * R * S in the
// node's space, quantised rotations, and every broken rule a clear error.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "base/scene.h"
#include "base/test_gltf.h"

namespace aof {
namespace {

using nlohmann::json;
using namespace test_gltf;

// One triangle drawn by node "Props" (translated by (0, 1, 0), under a root scaled by 2) at two
// instances: translations (0, 0, 0) and (5, 0, 0); rotations identity and a quarter turn
// about +y, as normalised int16 (the KHR_mesh_quantization form); scales 1 and 2.
struct Instanced {
  std::vector<unsigned char> bin;
  json doc;

  Instanced() {
    const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint16_t indices[4] = {0, 1, 2, 0};
    const float translations[6] = {0, 0, 0, 5, 0, 0};
    const int16_t s = 23170;  // round(32767 sin(pi / 4))
    const int16_t rotations[8] = {0, 0, 0, 32767, 0, s, 0, s};
    const float scales[6] = {1, 1, 1, 2, 2, 2};
    json views = json::array();
    auto add = [&](const void* p, size_t n) { appendView(bin, views, p, n); };
    add(positions, sizeof positions);
    add(indices, sizeof indices);
    add(translations, sizeof translations);
    add(rotations, sizeof rotations);
    add(scales, sizeof scales);
    doc = {{"asset", {{"version", "2.0"}}},
           {"extensionsUsed", {"EXT_mesh_gpu_instancing", "KHR_mesh_quantization"}},
           {"extensionsRequired", {"EXT_mesh_gpu_instancing", "KHR_mesh_quantization"}},
           {"scene", 0},
           {"scenes", {{{"nodes", {0}}}}},
           {"nodes",
            {{{"name", "Root"}, {"scale", {2, 2, 2}}, {"children", {1}}},
             {{"name", "Props"},
              {"mesh", 0},
              {"translation", {0, 1, 0}},
              {"extensions",
               {{"EXT_mesh_gpu_instancing",
                 {{"attributes", {{"TRANSLATION", 2}, {"ROTATION", 3}, {"SCALE", 4}}}}}}}}}},
           {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
           {"accessors",
            {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
             {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
             {{"bufferView", 2}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}},
             {{"bufferView", 3},
              {"componentType", 5122},
              {"normalized", true},
              {"count", 2},
              {"type", "VEC4"}},
             {{"bufferView", 4}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}}}},
           {"bufferViews", views}};
  }

  std::vector<unsigned char> file() const {
    json d = doc;
    d["buffers"] = {{{"byteLength", bin.size()}}};
    return glb(d, bin);
  }
  std::vector<unsigned char> file(const std::function<void(json&)>& edit) const {
    Instanced copy = *this;
    edit(copy.doc);
    return copy.file();
  }
  static json& ext(json& d) { return d["nodes"][1]["extensions"]["EXT_mesh_gpu_instancing"]; }
};

TEST(GpuInstancing, EachInstanceIsItsTransformInTheNodesSpace) {
  const Scene scene = load(Instanced().file());
  const glm::dmat4 node = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 1, 0));
  const glm::dmat4 root = glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
  const glm::dmat4 second =
      glm::translate(glm::dmat4(1.0), glm::dvec3(5, 0, 0)) *
      glm::mat4_cast(glm::angleAxis(glm::radians(90.0), glm::dvec3(0, 1, 0))) *
      glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
  const glm::dvec3 corner(1, 0, 0);
  const TriangleMesh world = scene.worldGeometry();
  ASSERT_EQ(world.triangleCount(), 2u);
  const glm::dvec3 first = root * node * glm::dvec4(corner, 1.0);
  const glm::dvec3 turned = root * node * second * glm::dvec4(corner, 1.0);  // (10, 2, -4)
  EXPECT_NEAR(glm::length(glm::dvec3(world.positions[world.indices[1]]) - first), 0.0, 1e-6);
  EXPECT_NEAR(glm::length(glm::dvec3(world.positions[world.indices[4]]) - turned), 0.0, 1e-4);
  EXPECT_NEAR(turned.x, 10.0, 1e-4);
  EXPECT_NEAR(turned.z, -4.0, 1e-4);
  // The world box, found without building the world mesh, is that mesh's box.
  const Box box = scene.worldBounds(), expected = world.bounds();
  EXPECT_EQ(box.min, expected.min);
  EXPECT_EQ(box.max, expected.max);
  // The node's subtree in its own space: the instances, not the node's transform.
  const TriangleMesh local = scene.objectGeometry(1);
  ASSERT_EQ(local.triangleCount(), 2u);
  EXPECT_NEAR(glm::length(glm::dvec3(local.positions[local.indices[4]]) -
                          glm::dvec3(second * glm::dvec4(corner, 1.0))),
              0.0, 1e-4);
  // Without the extension the same file draws the triangle once.
  const Scene plain = load(Instanced().file([](json& d) {
    d["nodes"][1].erase("extensions");
    d["extensionsRequired"] = {"KHR_mesh_quantization"};
  }));
  EXPECT_EQ(plain.worldGeometry().triangleCount(), 1u);
}

TEST(GpuInstancing, OwnAttributesOnlyCountAndZeroInstancesDrawNothing) {
  const Instanced s;
  const Scene ids = load(s.file([](json& d) {
    Instanced::ext(d)["attributes"] = {{"_ID", 2}};  // two VEC3 values: two identity copies
  }));
  EXPECT_EQ(ids.worldGeometry().triangleCount(), 2u);
  const Scene none = load(s.file([](json& d) {
    d["accessors"][2]["count"] = 0;
    Instanced::ext(d)["attributes"] = {{"TRANSLATION", 2}};
  }));
  EXPECT_EQ(none.worldGeometry().triangleCount(), 0u);
}

TEST(GpuInstancing, EveryBrokenRuleIsAClearError) {
  const Instanced s;
  expectRefused(s.file([](json& d) { d["accessors"][4]["count"] = 1; }),
                "attribute SCALE has 1 instances where another has 2");
  expectRefused(s.file([](json& d) { Instanced::ext(d)["attributes"] = json::object(); }),
                "EXT_mesh_gpu_instancing has no attributes");
  expectRefused(s.file([](json& d) { Instanced::ext(d)["attributes"]["ROTATION"] = 9; }),
                "accessor 9, which does not exist");
  expectRefused(s.file([](json& d) { Instanced::ext(d)["attributes"]["ROTATION"] = 2; }),
                "has 3 components, expected 4");
  expectRefused(s.file([](json& d) { Instanced::ext(d)["attributes"]["SHEAR"] = 2; }),
                "unknown attribute SHEAR");
  expectRefused(s.file([](json& d) { Instanced::ext(d)["attributes"]["SCALE"] = -1; }),
                "attribute SCALE is not an accessor index");
  expectRefused(s.file([](json& d) {
    for (int a : {2, 3, 4}) d["accessors"][a]["count"] = 3;
  }),
                "reads past the end of bufferView");
  Instanced zero = s;
  const size_t rotationsAt = zero.doc["bufferViews"][3]["byteOffset"].get<size_t>();
  std::fill_n(zero.bin.begin() + static_cast<std::ptrdiff_t>(rotationsAt), 8, 0);
  expectRefused(zero.file(), "ROTATION of instance 0 is zero or not finite");
}

TEST(GpuInstancing, TooManyTrianglesOrInstancesAreRefusedBeforeTheyAreMade) {
  // A 1 MiB file asking for 2^20 copies of 100 triangles: more than Scene::kMaxTriangles.
  // (The count is checked before any accessor is read.)
  Instanced s;
  const size_t copies = size_t{1} << 20;
  s.doc["accessors"][1]["count"] = 300;
  s.doc["accessors"].push_back(
      {{"bufferView", 5}, {"componentType", 5121}, {"count", copies}, {"type", "SCALAR"}});
  align4(s.bin);
  const size_t indicesAt = s.bin.size();
  s.bin.resize(indicesAt + 600, 0);  // 300 zero indices: 100 degenerate triangles
  s.doc["bufferViews"][1] = {{"buffer", 0}, {"byteOffset", indicesAt}, {"byteLength", 600}};
  s.doc["bufferViews"].push_back(
      {{"buffer", 0}, {"byteOffset", s.bin.size()}, {"byteLength", copies}});
  s.bin.resize(s.bin.size() + copies, 0);
  Instanced::ext(s.doc)["attributes"] = {{"_ID", 5}};
  expectRefused(s.file(), "draws more than 67108864 triangles or vertices");
  // 2^20 + 1 instances, and the budget is the scene's: two nodes of 2^19 + 1 each. A node
  // without a mesh instances nothing and is not charged.
  s.doc["accessors"][1]["count"] = 3;
  s.doc["accessors"][5]["count"] = copies + 1;
  s.doc["bufferViews"][5]["byteLength"] = copies + 1;
  s.bin.resize(s.bin.size() + 1, 0);
  expectRefused(s.file(), "the scene has more than 1048576 instances");
  s.doc["accessors"][5]["count"] = copies / 2 + 1;
  s.doc["nodes"][0]["children"] = {1, 2};
  s.doc["nodes"].push_back(s.doc["nodes"][1]);
  s.doc["nodes"][2]["name"] = "MoreProps";
  expectRefused(s.file(), "the scene has more than 1048576 instances");
  s.doc["nodes"][2].erase("mesh");
  EXPECT_EQ(load(s.file()).worldGeometry().triangleCount(), copies / 2 + 1);
}

}  // namespace
}  // namespace aof
