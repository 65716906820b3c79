// EXT_meshopt_compression and the required-extension policy, through Scene::loadFromMemory:
// files built here with meshoptimizer's own encoders load as the same geometry as their plain
// versions, and every broken rule is a clear error.
#include <unistd.h>

#include "base/gltf_meshopt.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/scene.h"
#include "base/shapes.h"
#include "base/test_gltf.h"

namespace aof {
namespace {

using nlohmann::json;
using namespace test_gltf;

// A sphere as one primitive: float positions, octahedral normals (4 x int8, normalized), uint32
// triangles. Plain: one buffer holds the three views as they are. Compressed: buffer 0 (the
// GLB chunk) holds the compressed views and buffer 1 is the fallback buffer, with no data.
struct Sphere {
  TriangleMesh mesh = shapes::uvSphere({0.5, 1.0, -2.0}, 1.5, 24, 12);
  std::vector<int8_t> normals;         // 4 per vertex, as the octahedral filter stores them
  std::vector<int8_t> decodedNormals;  // what the filter decodes them to: the plain file's

  Sphere() {
    std::vector<float> n(4 * mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const glm::vec3 d = glm::normalize(mesh.positions[i] - glm::vec3(0.5f, 1.0f, -2.0f));
      n[4 * i] = d.x, n[4 * i + 1] = d.y, n[4 * i + 2] = d.z, n[4 * i + 3] = 0.0f;
    }
    normals.resize(n.size());
    meshopt_encodeFilterOct(normals.data(), mesh.positions.size(), 4, 8, n.data());
    decodedNormals = normals;
    meshopt_decodeFilterOct(decodedNormals.data(), mesh.positions.size(), 4);
  }

  size_t vertices() const { return mesh.positions.size(); }

  json doc(bool compressed) const {
    json d = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"name", "Ball"}, {"mesh", 0}}}},
        {"meshes",
         {{{"primitives", {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}}}}}}},
        {"accessors",
         {{{"bufferView", 0}, {"componentType", 5126}, {"count", vertices()}, {"type", "VEC3"}},
          {{"bufferView", 1},
           {"componentType", 5120},
           {"normalized", true},
           {"count", vertices()},
           {"type", "VEC3"}},
          {{"bufferView", 2},
           {"componentType", 5125},
           {"count", mesh.indices.size()},
           {"type", "SCALAR"}}}}};
    if (compressed) {
      d["extensionsUsed"] = {"EXT_meshopt_compression"};
      d["extensionsRequired"] = {"EXT_meshopt_compression"};
    }
    return d;
  }

  std::vector<unsigned char> plain() const {
    std::vector<unsigned char> bin = bytesOf(mesh.positions.data(), 12 * vertices());
    const size_t normalsAt = bin.size();
    const std::vector<unsigned char> n = bytesOf(decodedNormals.data(), decodedNormals.size());
    bin.insert(bin.end(), n.begin(), n.end());
    const size_t indicesAt = bin.size();
    const std::vector<unsigned char> i = bytesOf(mesh.indices.data(), 4 * mesh.indices.size());
    bin.insert(bin.end(), i.begin(), i.end());
    json d = doc(false);
    d["bufferViews"] = {
        {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 12 * vertices()}, {"byteStride", 12}},
        {{"buffer", 0},
         {"byteOffset", normalsAt},
         {"byteLength", normals.size()},
         {"byteStride", 4}},
        {{"buffer", 0}, {"byteOffset", indicesAt}, {"byteLength", i.size()}}};
    d["buffers"] = {{{"byteLength", bin.size()}}};
    return glb(d, bin);
  }

  // The three views' extension objects, with their compressed bytes appended to `bin`.
  std::vector<json> compress(std::vector<unsigned char>& bin) const {
    auto attributes = [&](const void* data, size_t stride, const char* filter) {
      std::vector<unsigned char> out(meshopt_encodeVertexBufferBound(vertices(), stride));
      out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), data, vertices(), stride));
      align4(bin);
      json e = {{"buffer", 0},          {"byteOffset", bin.size()}, {"byteLength", out.size()},
                {"byteStride", stride}, {"count", vertices()},      {"mode", "ATTRIBUTES"}};
      if (filter) e["filter"] = filter;
      bin.insert(bin.end(), out.begin(), out.end());
      return e;
    };
    std::vector<json> ext{attributes(mesh.positions.data(), 12, nullptr),
                          attributes(normals.data(), 4, "OCTAHEDRAL")};
    std::vector<unsigned char> out(meshopt_encodeIndexBufferBound(mesh.indices.size(), vertices()));
    out.resize(meshopt_encodeIndexBuffer(out.data(), out.size(), mesh.indices.data(),
                                         mesh.indices.size()));
    align4(bin);
    ext.push_back({{"buffer", 0},
                   {"byteOffset", bin.size()},
                   {"byteLength", out.size()},
                   {"byteStride", 4},
                   {"count", mesh.indices.size()},
                   {"mode", "TRIANGLES"}});
    bin.insert(bin.end(), out.begin(), out.end());
    return ext;
  }

  // The compressed file's JSON and binary chunk, `edit` applied to the JSON.
  std::pair<json, std::vector<unsigned char>> compressedParts(
      const std::function<void(json&)>& edit = {}) const {
    std::vector<unsigned char> bin;
    const std::vector<json> ext = compress(bin);
    json d = doc(true);
    const size_t lengths[3] = {12 * vertices(), normals.size(), 4 * mesh.indices.size()};
    const size_t strides[3] = {12, 4, 0};
    size_t at = 0;
    for (int v = 0; v < 3; ++v) {
      json view = {{"buffer", 1}, {"byteOffset", at}, {"byteLength", lengths[v]}};
      if (strides[v]) view["byteStride"] = strides[v];
      view["extensions"] = {{"EXT_meshopt_compression", ext[v]}};
      d["bufferViews"].push_back(view);
      at += (lengths[v] + 15) / 16 * 16;
    }
    d["buffers"] = {
        {{"byteLength", bin.size()}},
        {{"byteLength", at}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}};
    if (edit) edit(d);
    return {d, bin};
  }

  std::vector<unsigned char> compressed(const std::function<void(json&)>& edit = {}) const {
    const auto [d, bin] = compressedParts(edit);
    return glb(d, bin);
  }
};

// Each triangle turned to start at its smallest index (the index codec may rotate a
// triangle's corners; the winding stays).
std::vector<uint32_t> rotated(std::vector<uint32_t> indices) {
  for (size_t t = 0; t < indices.size(); t += 3) {
    const auto first = std::min_element(indices.begin() + t, indices.begin() + t + 3);
    std::rotate(indices.begin() + t, first, indices.begin() + t + 3);
  }
  return indices;
}

void expectSameGeometry(const Scene& a, const Scene& b) {
  const TriangleMesh ga = a.worldGeometry(), gb = b.worldGeometry();
  ASSERT_EQ(rotated(ga.indices), rotated(gb.indices));
  ASSERT_EQ(ga.positions, gb.positions);
  ASSERT_EQ(ga.normals.size(), gb.normals.size());
  for (size_t i = 0; i < ga.normals.size(); ++i) EXPECT_EQ(ga.normals[i], gb.normals[i]) << i;
}

TEST(MeshoptCompression, DecodesToTheSameGeometryAsThePlainFile) {
  const Sphere s;
  const Scene plain = load(s.plain()), compressed = load(s.compressed());
  ASSERT_EQ(plain.worldGeometry().triangleCount(), s.mesh.triangleCount());
  expectSameGeometry(plain, compressed);
  // The filter's octahedral normals, decoded, point where the sphere's do.
  const TriangleMesh g = compressed.worldGeometry();
  for (size_t i = 0; i < g.positions.size(); i += 37)
    EXPECT_GT(glm::dot(g.normals[i], glm::normalize(g.positions[i] - glm::vec3(0.5f, 1.0f, -2.0f))),
              0.99f);
}

TEST(MeshoptCompression, ReadsTheCompressedDataFromAnExternalBuffer) {
  const Sphere s;
  auto [d, bin] = s.compressedParts();
  const auto dir = std::filesystem::temp_directory_path() /
                   ("aofield_meshopt_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "ball data.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(bin.data()), static_cast<std::streamsize>(bin.size()));
  // As gltfpack -c writes a .gltf: the compressed buffer a file, the fallback one no data.
  d["buffers"][0] = {{"byteLength", bin.size()}, {"uri", "ball%20data.bin"}};
  const std::string text = d.dump();
  const Scene external =
      Scene::loadFromMemory(std::as_bytes(std::span(text.data(), text.size())), "ball.gltf", dir);
  expectSameGeometry(load(s.plain()), external);
  std::filesystem::remove_all(dir);
}

TEST(MeshoptCompression, EveryBrokenRuleIsAClearError) {
  const Sphere s;
  auto ext = [](json& d, int view) -> json& {
    return d["bufferViews"][view]["extensions"]["EXT_meshopt_compression"];
  };
  expectRefused(s.compressed([&](json& d) { ext(d, 0)["byteLength"] = 40; }),
                "bufferView 0: the compressed data is corrupt");
  expectRefused(s.compressed([&](json& d) { ext(d, 0)["byteOffset"] = 1u << 30; }),
                "bufferView 0 reads past the end of buffer 0");
  expectRefused(s.compressed([&](json& d) { ext(d, 0)["count"] = 5; }),
                "bufferView 0's byteLength is not byteStride times count");
  expectRefused(s.compressed([&](json& d) { d["bufferViews"][0]["byteStride"] = 16; }),
                "byteStride differs");
  expectRefused(s.compressed([&](json& d) { ext(d, 0)["mode"] = "ZIP"; }), "unknown mode 'ZIP'");
  expectRefused(s.compressed([&](json& d) { ext(d, 1)["filter"] = "QUATERNION"; }),
                "QUATERNION filter needs a byteStride of 8");
  expectRefused(s.compressed([&](json& d) { ext(d, 2)["mode"] = "ATTRIBUTES"; }),
                "bufferView 2: the compressed data is corrupt");
  const size_t indexCount = s.mesh.indices.size();
  expectRefused(s.compressed([&](json& d) {
    ext(d, 2)["byteStride"] = 8;
    ext(d, 2)["count"] = indexCount / 2;
  }),
                "TRIANGLES needs a byteStride of 2 or 4");
  expectRefused(s.compressed([&](json& d) {
    ext(d, 2)["count"] = indexCount - 1;
    d["bufferViews"][2]["byteLength"] = 4 * (indexCount - 1);
  }),
                "TRIANGLES needs a count divisible by 3");
  expectRefused(s.compressed([&](json& d) { ext(d, 2)["buffer"] = 7; }), "buffer 7");
  // A view that claims gigabytes from a few bytes is refused before anything is allocated.
  expectRefused(s.compressed([&](json& d) {
    d["bufferViews"][0]["byteLength"] = 12u << 28;
    d["bufferViews"][0]["byteStride"] = 12;
    ext(d, 0)["count"] = 1u << 28;
  }),
                "more than 256 times its compressed size");
  // Nor are views that decode the same compressed bytes over and over: here 200 views of
  // 1 MiB of zeros (16 KiB compressed) in a file of about 50 KiB.
  {
    const std::vector<unsigned char> zeros(1u << 20, 0);
    std::vector<unsigned char> bin(meshopt_encodeVertexBufferBound(1u << 16, 16));
    bin.resize(meshopt_encodeVertexBuffer(bin.data(), bin.size(), zeros.data(), 1u << 16, 16));
    json d = s.doc(true);
    for (int k = 0; k < 200; ++k)
      d["bufferViews"].push_back({{"buffer", 1},
                                  {"byteLength", zeros.size()},
                                  {"extensions",
                                   {{"EXT_meshopt_compression",
                                     {{"buffer", 0},
                                      {"byteLength", bin.size()},
                                      {"byteStride", 16},
                                      {"count", 1u << 16},
                                      {"mode", "ATTRIBUTES"}}}}}});
    d["buffers"] = {{{"byteLength", bin.size()}},
                    {{"byteLength", zeros.size()},
                     {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}};
    expectRefused(glb(d, bin), "more than 256 times the bytes of the file and its buffers");
  }
  // The fallback buffer holds no data for a view without the extension.
  expectRefused(s.compressed([&](json& d) { d["bufferViews"][0].erase("extensions"); }),
                "which has no data");
}

TEST(RequiredExtensions, QuantizedPositionsLoadAndUndecodableGeometryIsRefused) {
  // KHR_mesh_quantization: int16 positions (each VEC3 padded to 8 bytes, as the extension
  // requires), the dequantisation in the node's scale.
  const int16_t positions[12] = {0, 0, 0, 0, 1000, 0, 0, 0, 0, 1000, 0, 0};
  const uint16_t indices[4] = {0, 1, 2, 0};
  std::vector<unsigned char> bin = bytesOf(positions, sizeof positions);
  const std::vector<unsigned char> i = bytesOf(indices, sizeof indices);
  bin.insert(bin.end(), i.begin(), i.end());
  json d = {{"asset", {{"version", "2.0"}}},
            {"extensionsUsed", {"KHR_mesh_quantization", "KHR_materials_clearcoat"}},
            {"extensionsRequired", {"KHR_mesh_quantization", "KHR_materials_clearcoat"}},
            {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", {{{"name", "Tri"}, {"mesh", 0}, {"scale", {0.002, 0.002, 0.002}}}}},
            {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
            {"accessors",
             {{{"bufferView", 0}, {"componentType", 5122}, {"count", 3}, {"type", "VEC3"}},
              {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}}},
            {"bufferViews",
             {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 24}, {"byteStride", 8}},
              {{"buffer", 0}, {"byteOffset", 24}, {"byteLength", 8}}}},
            {"buffers", {{{"byteLength", bin.size()}}}}};
  const TriangleMesh g = load(glb(d, bin)).worldGeometry();
  ASSERT_EQ(g.triangleCount(), 1u);
  EXPECT_NEAR(g.positions[g.indices[1]].x, 2.0f, 1e-6f);
  EXPECT_NEAR(g.positions[g.indices[2]].y, 2.0f, 1e-6f);
  for (const char* ext : {"KHR_meshopt_compression", "EXT_made_up_geometry"}) {
    json refused = d;
    refused["extensionsRequired"].push_back(ext);
    expectRefused(glb(refused, bin), std::string("requires the unsupported extension ") + ext);
  }
}

}  // namespace
}  // namespace aof
