// Skins and morph targets through Scene::loadFromMemory: each node's mesh as it poses it (glTF
// 2.0 3.7.3.3: joints replace the skinned node's own transform), placed like any mesh, and
// every broken rule a clear error.
#include <cstdint>
#include <cstring>
#include <functional>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "base/scene.h"
#include "base/test_gltf.h"

namespace aof {
namespace {

using nlohmann::json;
using namespace test_gltf;

// One triangle (0,0,0) (1,0,0) (0,1,0) drawn by node "Skinned" (translated by (100, 0, 0), which
// skinning ignores), under "Root" (scale 2), with a skin of two joints under "Root" too:
// "A" translated by (0, 5, 0), "B" by (0, 0, 3) with the inverse bind matrix translate(0, 0, -1).
// Vertex 0 follows A, vertex 1 B, vertex 2 both with weights 3 and 1 (normalised to 0.75, 0.25).
// One morph target moves vertex 0 by (0, 0, 1); the mesh's default weight is 0.
struct Rigged {
  std::vector<unsigned char> bin;
  json doc;

  Rigged() {
    const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint16_t indices[4] = {0, 1, 2, 0};
    const uint8_t joints[12] = {0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0};
    const float weights[12] = {1, 0, 0, 0, 1, 0, 0, 0, 3, 1, 0, 0};
    float ibm[32] = {};
    for (int m = 0; m < 2; ++m)
      for (int k = 0; k < 4; ++k) ibm[16 * m + 5 * k] = 1.0f;
    ibm[16 + 14] = -1.0f;  // column 3, row 2 of the second: translate(0, 0, -1)
    const float target[9] = {0, 0, 1, 0, 0, 0, 0, 0, 0};
    json views = json::array();
    auto add = [&](const void* p, size_t n) { appendView(bin, views, p, n); };
    add(positions, sizeof positions);
    add(indices, sizeof indices);
    add(joints, sizeof joints);
    add(weights, sizeof weights);
    add(ibm, sizeof ibm);
    add(target, sizeof target);
    doc = {{"asset", {{"version", "2.0"}}},
           {"scene", 0},
           {"scenes", {{{"nodes", {0}}}}},
           {"nodes",
            {{{"name", "Root"}, {"scale", {2, 2, 2}}, {"children", {1, 2, 3}}},
             {{"name", "Skinned"}, {"mesh", 0}, {"skin", 0}, {"translation", {100, 0, 0}}},
             {{"name", "A"}, {"translation", {0, 5, 0}}},
             {{"name", "B"}, {"translation", {0, 0, 3}}}}},
           {"skins", {{{"joints", {2, 3}}, {"inverseBindMatrices", 4}}}},
           {"meshes",
            {{{"primitives",
               {{{"attributes", {{"POSITION", 0}, {"JOINTS_0", 2}, {"WEIGHTS_0", 3}}},
                 {"indices", 1},
                 {"targets", {{{"POSITION", 5}}}}}}},
              {"weights", {0.0}}}}},
           {"accessors",
            {{{"bufferView", 0},
              {"componentType", 5126},
              {"count", 3},
              {"type", "VEC3"},
              {"min", {0, 0, 0}},
              {"max", {1, 1, 0}}},
             {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
             {{"bufferView", 2}, {"componentType", 5121}, {"count", 3}, {"type", "VEC4"}},
             {{"bufferView", 3}, {"componentType", 5126}, {"count", 3}, {"type", "VEC4"}},
             {{"bufferView", 4}, {"componentType", 5126}, {"count", 2}, {"type", "MAT4"}},
             {{"bufferView", 5}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}}}},
           {"bufferViews", views},
           {"buffers", {{{"byteLength", bin.size()}}}}};
  }

  std::vector<unsigned char> bytes() const { return glb(doc, bin); }
};

// World positions of the rest-pose joints (A: Root * translate(0, 5, 0); B: Root *
// translate(0, 0, 3) * translate(0, 0, -1)) applied to a point, with Root's scale 2.
glm::dvec3 byA(const glm::dvec3& p) {
  return 2.0 * (p + glm::dvec3(0, 5, 0));
}
glm::dvec3 byB(const glm::dvec3& p) {
  return 2.0 * (p + glm::dvec3(0, 0, 2));
}

void expectNear(const glm::vec3& got, const glm::dvec3& want) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], 1e-5) << "axis " << k;
}

TEST(Skinning, JointsReplaceTheSkinnedNodesTransform) {
  const Scene scene = load(Rigged().bytes());
  const TriangleMesh world = scene.worldGeometry();
  ASSERT_EQ(world.positions.size(), 3u);
  expectNear(world.positions[world.indices[0]], byA({0, 0, 0}));
  expectNear(world.positions[world.indices[1]], byB({1, 0, 0}));
  expectNear(world.positions[world.indices[2]], 0.75 * byA({0, 1, 0}) + 0.25 * byB({0, 1, 0}));
  // The object's space is Root's: the same points without its scale.
  const TriangleMesh object = scene.objectGeometry(scene.findNode("Root"));
  expectNear(object.positions[object.indices[0]], byA({0, 0, 0}) / 2.0);
  // The skinned node's own subtree: the same world points, in its space.
  const TriangleMesh own = scene.objectGeometry(scene.findNode("Skinned"));
  expectNear(own.positions[own.indices[1]], (byB({1, 0, 0}) / 2.0) - glm::dvec3(100, 0, 0));
  // The unposed mesh is still there, for the nodes that draw it as it is.
  EXPECT_EQ(scene.meshes()[0].geometry.positions[1], glm::vec3(1, 0, 0));
}

TEST(Skinning, WeightlessVerticesKeepTheNodesTransformAndUnskinnedNodesTheirMesh) {
  Rigged r;
  const float none[4] = {0, 0, 0, 0};
  std::memcpy(&r.bin[r.doc["bufferViews"][3]["byteOffset"].get<size_t>()], none, sizeof none);
  r.doc["nodes"][0]["children"].push_back(4);
  r.doc["nodes"].push_back({{"name", "Plain"}, {"mesh", 0}, {"translation", {0, 0, 7}}});
  const Scene scene = load(r.bytes());
  const TriangleMesh skinned = scene.objectGeometry(scene.findNode("Root"));
  ASSERT_EQ(skinned.positions.size(), 6u);
  // Vertex 0 of the skinned node has no weight: Root * translate(100, 0, 0), in Root's space.
  expectNear(skinned.positions[skinned.indices[0]], {100, 0, 0});
  expectNear(skinned.positions[skinned.indices[1]], byB({1, 0, 0}) / 2.0);
  // The node without a skin draws the mesh through its own transform.
  expectNear(skinned.positions[skinned.indices[4]], {1, 0, 7});
}

// glTF ignores a skinned node's own transform, but the posed mesh is placed in the node's
// space: where that space is singular (a parent scaled to 0 hides its subtree), the node's
// mesh is drawn through it, collapsed as it would be unskinned, rather than the file refused.
TEST(Skinning, ASingularNodeTransformCollapsesTheMeshAsUnskinned) {
  Rigged r;
  r.doc["nodes"][1]["scale"] = {0, 1, 1};
  const TriangleMesh world = load(r.bytes()).worldGeometry();
  ASSERT_EQ(world.positions.size(), 3u);
  for (const glm::vec3& p : world.positions) EXPECT_EQ(p.x, 200.0f);
}

// Targets may share one accessor, and one without a bufferView costs the file nothing: their
// count is bounded before any is read (found in review: 80 targets of 2^20 vertices in a
// 1.7 KB file took 2.1 GB).
TEST(MorphTargets, TheirCountIsBoundedBeforeAnyIsRead) {
  const size_t n = size_t{1} << 20;
  const uint32_t index = 0;
  const float value[3] = {0, 0, 1};
  std::vector<unsigned char> bin = bytesOf(&index, 4);
  const std::vector<unsigned char> v = bytesOf(value, sizeof value);
  bin.insert(bin.end(), v.begin(), v.end());
  json targets = json::array();
  for (int t = 0; t < 40; ++t) targets.push_back({{"POSITION", 0}});
  const json doc = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"targets", targets}}}}}}},
      {"accessors",
       {{{"componentType", 5126},
         {"count", n},
         {"type", "VEC3"},
         {"sparse",
          {{"count", 1},
           {"indices", {{"bufferView", 0}, {"componentType", 5125}}},
           {"values", {{"bufferView", 1}}}}}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 4}},
        {{"buffer", 0}, {"byteOffset", 4}, {"byteLength", 12}}}},
      {"buffers", {{{"byteLength", bin.size()}}}}};
  expectRefused(glb(doc, bin), "morph targets hold more than 16777216 displacements");
}

TEST(MorphTargets, TheNodesWeightsOverrideTheMeshs) {
  Rigged r;
  r.doc["nodes"][1].erase("skin");
  r.doc["meshes"][0]["weights"] = {0.5};
  {
    const Scene scene = load(r.bytes());
    const TriangleMesh object = scene.objectGeometry(scene.findNode("Skinned"));
    expectNear(object.positions[object.indices[0]], {0, 0, 0.5});
    expectNear(object.positions[object.indices[1]], {1, 0, 0});
  }
  r.doc["nodes"][1]["weights"] = {-2.0};
  {
    const Scene scene = load(r.bytes());
    const TriangleMesh world = scene.worldGeometry();
    expectNear(world.positions[world.indices[0]], glm::dvec3(2.0 * 100, 0, 2.0 * -2.0));
  }
  // Morphed, then skinned: the target moves vertex 0 before joint A carries it.
  r.doc["nodes"][1]["skin"] = 0;
  r.doc["nodes"][1]["weights"] = {1.0};
  const Scene scene = load(r.bytes());
  const TriangleMesh world = scene.worldGeometry();
  expectNear(world.positions[world.indices[0]], byA({0, 0, 1}));
}

TEST(Skinning, EveryBrokenRuleIsAClearError) {
  auto refused = [](const std::function<void(Rigged&)>& change, const std::string& needle) {
    Rigged r;
    change(r);
    expectRefused(r.bytes(), needle);
  };
  refused([](Rigged& r) { r.doc["nodes"][1]["skin"] = 3; }, "refers to a missing skin");
  refused([](Rigged& r) { r.doc["skins"][0]["joints"] = {2, 9}; }, "missing joint node 9");
  refused([](Rigged& r) { r.doc["skins"][0]["joints"] = {2}; },
          "names joint 1, but its skin has 1");
  refused(
      [](Rigged& r) {
        r.doc["skins"][0]["joints"] = {2, 3, 0};
      },
      "fewer inverseBindMatrices than joints");
  refused([](Rigged& r) { r.doc["meshes"][0]["primitives"][0]["attributes"].erase("WEIGHTS_0"); },
          "JOINTS_0 without WEIGHTS_0");
  refused(
      [](Rigged& r) {
        const float negative = -1.0f;
        std::memcpy(&r.bin[r.doc["bufferViews"][3]["byteOffset"].get<size_t>()], &negative, 4);
      },
      "negative or non-finite weight at vertex 0");
  refused([](Rigged& r) { r.doc["accessors"][3]["count"] = 2; },
          "WEIGHTS_0 has 2 elements, not one per vertex (3)");
  refused([](Rigged& r) { r.doc["accessors"][5]["count"] = 2; },
          "morph target 0 POSITION has 2 elements");
  refused(
      [](Rigged& r) {
        const float huge = 1e38f;
        std::memcpy(&r.bin[r.doc["bufferViews"][4]["byteOffset"].get<size_t>()], &huge, 4);
      },
      "inverse bind matrix 0 holds a non-finite or implausibly large value");
  refused([](Rigged& r) { r.doc["nodes"][1]["weights"] = {1e31}; },
          "posed mesh (skin or morph targets) has a non-finite or implausibly large position");
}

}  // namespace
}  // namespace aof
