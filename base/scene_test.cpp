#include "base/scene.h"

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/test_gltf.h"

namespace aof {
namespace {

Scene fromJson(const std::string& json) {
  return Scene::loadFromMemory(std::as_bytes(std::span(json.data(), json.size())), "test.gltf");
}

// One triangle, positions embedded as a data URI (3 vertices of 12 bytes, then 3 uint16 indices).
std::string triangleGltf(const std::string& nodeExtras,
                         const std::string& indices = "AAABAAIAAAA=") {
  // positions (0,0,0) (1,0,0) (0,1,0) as float32 little endian, base64
  const std::string pos = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
    "nodes":[{"name":"Parent","translation":[1,2,3],"children":[1]},{"name":"Tri","mesh":0,"scale":[2,2,2])" +
         nodeExtras + R"(}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                 {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],
    "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":8}],
    "buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" +
         pos + indices + R"("}]})";
}

TEST(Scene, LoadsTreeTransformsAndExtras) {
  const Scene s = fromJson(triangleGltf(R"(,"extras":{"aofield":{"res":[8,4,2],"padding":0.5}})"));
  ASSERT_EQ(s.nodes().size(), 2u);
  const Node& tri = s.nodes()[1];
  EXPECT_EQ(tri.name, "Tri");
  EXPECT_EQ(tri.parent, 0);
  ASSERT_TRUE(tri.field);
  EXPECT_EQ(*tri.field->res, glm::ivec3(8, 4, 2));
  EXPECT_DOUBLE_EQ(*tri.field->padding, 0.5);
  EXPECT_EQ(glm::dvec3(tri.world[3]), glm::dvec3(1, 2, 3));
  const TriangleMesh world = s.worldGeometry();
  ASSERT_EQ(world.triangleCount(), 1u);
  EXPECT_EQ(world.positions[world.indices[1]], glm::vec3(3, 2, 3));
  // The object's geometry is in the node's own space: its scale is left out.
  const TriangleMesh local = s.objectGeometry(1);
  EXPECT_EQ(local.positions[local.indices[1]], glm::vec3(1, 0, 0));
}

// Parent (an object) -> Child (an object of its own) -> Grandchild, and Parent -> Plain: the
// parent's object leaves out the child's subtree, which the child's own field carries.
TEST(Scene, AnObjectLeavesOutDescendantsThatAreObjectsOfTheirOwn) {
  std::string json = triangleGltf("");
  const std::string nodes =
      R"("nodes":[{"name":"Parent","mesh":0,"children":[1,3],"extras":{"aodecal":{"height":1}}},
      {"name":"Child","mesh":0,"translation":[0,0,2],"children":[2],"extras":{"aofield":{}}},
      {"name":"Grandchild","mesh":0,"translation":[0,0,1]},
      {"name":"Plain","mesh":0,"translation":[3,0,0]}],)";
  const size_t begin = json.find("\"nodes\":[{");
  const size_t end = json.find("\"meshes\":");
  ASSERT_NE(begin, std::string::npos);
  json.replace(begin, end - begin, nodes);
  const Scene s = fromJson(json);
  ASSERT_EQ(s.nodes().size(), 4u);
  EXPECT_TRUE(s.nodes()[0].isObject() && s.nodes()[1].isObject());
  EXPECT_FALSE(s.nodes()[2].isObject() || s.nodes()[3].isObject());
  EXPECT_EQ(s.objectGeometry(0).triangleCount(), 2u);  // Parent and Plain
  EXPECT_EQ(s.objectGeometry(1).triangleCount(), 2u);  // Child and Grandchild
  const Box parent = s.objectGeometry(0).bounds();
  EXPECT_EQ(parent.max.z, 0.0);  // nothing of the child (z >= 2) is in it
  EXPECT_EQ(parent.max.x, 3.0 + 1.0);
  EXPECT_TRUE(s.isInObject(0, 0));
  EXPECT_TRUE(s.isInObject(3, 0));
  EXPECT_FALSE(s.isInObject(1, 0));
  EXPECT_FALSE(s.isInObject(2, 0));
  EXPECT_TRUE(s.isInObject(2, 1));
  EXPECT_FALSE(s.isInObject(0, 1));
}

TEST(Scene, InvertibleTransforms) {
  EXPECT_TRUE(isInvertible(glm::dmat4(1.0)));
  EXPECT_TRUE(isInvertible(glm::scale(glm::dmat4(1.0), glm::dvec3(1e-6, 1e6, -1))));
  EXPECT_FALSE(isInvertible(glm::scale(glm::dmat4(1.0), glm::dvec3(0, 1, 1))));
  glm::dmat4 coincide(1.0);
  coincide[1] = glm::dvec4(1, 1e-12, 0, 0);  // the Y axis on top of X
  EXPECT_FALSE(isInvertible(coincide));
}

TEST(Scene, ExtrasAsJsonString) {
  const Scene s = fromJson(triangleGltf(R"(,"extras":{"aofield":"{\"res\":[4,4,4]}"})"));
  ASSERT_TRUE(s.nodes()[1].field);
  EXPECT_EQ(*s.nodes()[1].field->res, glm::ivec3(4));
}

TEST(Scene, RejectsIndexOutOfRange) {
  // indices 0, 1, 7 (7 >= 3 vertices)
  EXPECT_THROW(fromJson(triangleGltf("", "AAABAAcAAAA=")), Error);
}

TEST(Scene, RejectsMalformedJson) {
  EXPECT_THROW(fromJson("{\"asset\": "), Error);
  EXPECT_THROW(fromJson("not json at all"), Error);
}

TEST(Scene, RejectsBadExtras) {
  EXPECT_THROW(fromJson(triangleGltf(R"(,"extras":{"aofield":{"res":[8,4]}})")), Error);
  EXPECT_THROW(fromJson(triangleGltf(R"(,"extras":{"aofield":{"res":[8,4,"x"]}})")), Error);
}

TEST(Scene, NullExtrasEntryAsksForNothing) {
  const Scene s = fromJson(triangleGltf(R"(,"extras":{"aofield":null,"aodecal":false})"));
  EXPECT_FALSE(s.nodes()[1].field);
  EXPECT_FALSE(s.nodes()[1].decal);
}

// Found in review: an accessor offset near 2^64 wrapped the bounds sum (an out-of-bounds read
// under ASan), and a sparse-only accessor's count was allocated before any check (48 GiB).
TEST(Scene, AccessorBoundsCannotWrapOrAskForUnbackedMemory) {
  std::string wrapped = triangleGltf("");
  const std::string first = R"("accessors":[{"bufferView":0,)";
  ASSERT_NE(wrapped.find(first), std::string::npos);
  wrapped.replace(wrapped.find(first), first.size(),
                  R"("accessors":[{"bufferView":0,"byteOffset":18446744073709551581,)");
  test_gltf::expectRefused(wrapped, "reads past the end");
  std::string sparse = triangleGltf("");
  const std::string positions =
      R"({"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]})";
  ASSERT_NE(sparse.find(positions), std::string::npos);
  sparse.replace(sparse.find(positions), positions.size(),
                 R"({"componentType":5126,"count":16777217,"type":"VEC3","sparse":{"count":1,)"
                 R"("indices":{"bufferView":1,"componentType":5123},"values":{"bufferView":0}}})");
  test_gltf::expectRefused(sparse, "has no bufferView and 16777217 elements");
}

// Found in review: copying or printing a parsed document recurses once per level, and the
// decoders of compressed files do both: 100,000 levels overflowed the stack.
TEST(Scene, JsonNestedDeeperThanAnyRealFileIsRefused) {
  for (const char* extension : {"EXT_meshopt_compression", "KHR_draco_mesh_compression", ""}) {
    std::string deep = std::string(R"({"asset":{"version":"2.0"},"extensionsUsed":[")") +
                       extension + R"("],"extras":)";
    deep += std::string(100000, '[') + std::string(100000, ']') + "}";
    test_gltf::expectRefused(deep, "nests deeper than 256 levels");
  }
  // Brackets inside strings do not count.
  std::string quoted = triangleGltf(R"(,"extras":{"note":")" + std::string(1000, '[') + R"("})");
  EXPECT_NO_THROW(fromJson(quoted));
}

// Found by hand: the walks over the node tree recursed once per level, and a chain of 200,000
// nodes (a 5 MB file) overflowed the stack.  Deeper than 1024 levels is refused; 1024 loads.
TEST(Scene, NodeTreesDeeperThanAnyRealFileAreRefused) {
  auto chain = [](int depth) {
    nlohmann::json nodes = nlohmann::json::array();
    for (int i = 0; i + 1 < depth; ++i) nodes.push_back({{"children", {i + 1}}});
    nodes.push_back({{"name", "Leaf"}});
    return nlohmann::json{{"asset", {{"version", "2.0"}}},
                          {"scene", 0},
                          {"scenes", {{{"nodes", {0}}}}},
                          {"nodes", nodes}}
        .dump();
  };
  EXPECT_EQ(fromJson(chain(1024)).findNode("Leaf"), 1023);
  test_gltf::expectRefused(chain(200000), "more than 1024 levels deep");
  // A cycle outside the default scene (each node with one parent, none a root) is refused too.
  test_gltf::expectRefused(
      std::string(R"({"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],"nodes":[{},)"
                  R"({"children":[2]},{"children":[1]}]})"),
      "cycle");
}

}  // namespace
}  // namespace aof
