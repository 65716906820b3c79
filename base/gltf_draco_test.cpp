// KHR_draco_mesh_compression through Scene::loadFromMemory: files built here with Draco's own
// encoder load as the geometry they were made from, and every broken rule is a clear error.
#include "base/gltf_draco.h"

#include <functional>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "base/scene.h"
#include "base/shapes.h"
#include "base/test_gltf.h"

namespace aof {
namespace {

using nlohmann::json;
using namespace test_gltf;

// A sphere with positions and normals, Draco-encoded into the GLB's only bufferView; the
// primitive's accessors have no data, as the extension writes them.
struct DracoSphere {
  TriangleMesh mesh = shapes::uvSphere({0.5, 1.0, -2.0}, 1.5, 24, 12);
  std::vector<unsigned char> bin;
  size_t points = 0, triangles = 0;

  explicit DracoSphere(bool sequential) {
    draco::TriangleSoupMeshBuilder builder;
    builder.Start(static_cast<int>(mesh.triangleCount()));
    const int position =
        builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int normal = builder.AddAttribute(draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32);
    for (size_t t = 0; t < mesh.triangleCount(); ++t) {
      const glm::vec3* p[3];
      const glm::vec3* n[3];
      for (int k = 0; k < 3; ++k) {
        p[k] = &mesh.positions[mesh.indices[3 * t + k]];
        n[k] = &mesh.normals[mesh.indices[3 * t + k]];
      }
      const draco::FaceIndex face(static_cast<uint32_t>(t));
      builder.SetAttributeValuesForFace(position, face, p[0], p[1], p[2]);
      builder.SetAttributeValuesForFace(normal, face, n[0], n[1], n[2]);
    }
    const std::unique_ptr<draco::Mesh> m = builder.Finalize();
    draco::Encoder encoder;
    if (sequential) {
      encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);  // floats stored as they are
    } else {
      encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
      encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, 10);
    }
    draco::EncoderBuffer out;
    EXPECT_TRUE(encoder.EncodeMeshToBuffer(*m, &out).ok());
    bin.assign(out.data(), out.data() + out.size());
    // What the decoder makes of it (edgebreaker may split points along its seams): the counts
    // the accessors carry.
    draco::DecoderBuffer in;
    in.Init(out.data(), out.size());
    const std::unique_ptr<draco::Mesh> decoded = draco::Decoder().DecodeMeshFromBuffer(&in).value();
    points = decoded->num_points();
    triangles = decoded->num_faces();
    positionId = m->attribute(position)->unique_id();
    normalId = m->attribute(normal)->unique_id();
  }

  uint32_t positionId = 0, normalId = 0;

  json doc() const {
    return {{"asset", {{"version", "2.0"}}},
            {"extensionsUsed", {"KHR_draco_mesh_compression"}},
            {"extensionsRequired", {"KHR_draco_mesh_compression"}},
            {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", {{{"name", "Ball"}, {"mesh", 0}}}},
            {"meshes",
             {{{"primitives",
                {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}},
                  {"indices", 2},
                  {"extensions",
                   {{"KHR_draco_mesh_compression",
                     {{"bufferView", 0},
                      {"attributes", {{"POSITION", positionId}, {"NORMAL", normalId}}}}}}}}}}}}},
            {"accessors",
             {{{"componentType", 5126}, {"count", points}, {"type", "VEC3"}},
              {{"componentType", 5126}, {"count", points}, {"type", "VEC3"}},
              {{"componentType", 5123}, {"count", 3 * triangles}, {"type", "SCALAR"}}}},
            {"bufferViews", {{{"buffer", 0}, {"byteLength", bin.size()}}}},
            {"buffers", {{{"byteLength", bin.size()}}}}};
  }

  std::vector<unsigned char> file(const std::function<void(json&)>& edit = {}) const {
    json d = doc();
    if (edit) edit(d);
    return glb(d, bin);
  }
};

double area(const TriangleMesh& m) {
  double sum = 0;
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    const glm::dvec3 a(m.positions[m.indices[3 * t]]), b(m.positions[m.indices[3 * t + 1]]),
        c(m.positions[m.indices[3 * t + 2]]);
    sum += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return sum;
}

TEST(DracoCompression, SequentialFloatsDecodeToTheSameTriangles) {
  const DracoSphere s(true);
  const TriangleMesh g = load(s.file()).worldGeometry();
  ASSERT_EQ(g.triangleCount(), s.mesh.triangleCount());
  for (size_t i = 0; i < g.indices.size(); ++i) {
    EXPECT_EQ(g.positions[g.indices[i]], s.mesh.positions[s.mesh.indices[i]]) << i;
    EXPECT_NEAR(glm::dot(g.normals[g.indices[i]], s.mesh.normals[s.mesh.indices[i]]), 1.0f, 1e-5f)
        << i;
  }
}

TEST(DracoCompression, QuantisedEdgebreakerKeepsTheSurface) {
  // 14-bit positions over the sphere's 3-unit box: each corner moves by at most half a step.
  // Edgebreaker drops the zero-area triangles at the poles; the area shows nothing else went.
  const DracoSphere s(false);
  const TriangleMesh g = load(s.file()).worldGeometry();
  ASSERT_EQ(g.triangleCount(), s.triangles);
  EXPECT_EQ(s.triangles, s.mesh.triangleCount() - 2 * 24);
  const double step = 3.0 / ((1 << 14) - 1);
  for (const glm::vec3& p : g.positions)
    EXPECT_NEAR(glm::length(glm::dvec3(p) - glm::dvec3(0.5, 1.0, -2.0)), 1.5, 1.5 * step + 0.02);
  EXPECT_NEAR(area(g), area(s.mesh), 1e-3 * area(s.mesh));
  const Box a = g.bounds(), b = s.mesh.bounds();
  EXPECT_NEAR(glm::length(glm::dvec3(a.min - b.min)), 0.0, 2 * step);
  EXPECT_NEAR(glm::length(glm::dvec3(a.max - b.max)), 0.0, 2 * step);
}

TEST(DracoCompression, EveryBrokenRuleIsAClearError) {
  const DracoSphere s(false);
  auto ext = [](json& d) -> json& {
    return d["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
  };
  expectRefused(s.file([&](json& d) { ext(d)["bufferView"] = 3; }), "has no valid bufferView");
  expectRefused(s.file([&](json& d) { d["bufferViews"][0]["byteOffset"] = 8; }),
                "bufferView 0 reads past the end of buffer 0");
  expectRefused(s.file([&](json& d) { d["bufferViews"][0]["byteLength"] = 40; }),
                "the compressed data is corrupt (Draco: ");
  expectRefused(s.file([&](json& d) { ext(d)["attributes"]["NORMAL"] = 7; }),
                "NORMAL: the bitstream has no attribute 7");
  expectRefused(s.file([&](json& d) { ext(d)["attributes"]["TEXCOORD_0"] = s.normalId; }),
                "TEXCOORD_0 is compressed but not among the primitive's attributes");
  expectRefused(s.file([&](json& d) { d["accessors"][1]["type"] = "VEC2"; }),
                "the accessor's type does not match the 3 components in the bitstream");
  expectRefused(s.file([&](json& d) { d["accessors"][0]["count"] = s.points + 1; }),
                "the accessor's count differs from the " + std::to_string(s.points) + " points");
  expectRefused(s.file([&](json& d) { d["accessors"][2]["count"] = 3; }),
                "the indices accessor's count differs");
  expectRefused(s.file([&](json& d) { ext(d)["attributes"] = json::array(); }),
                "has no attributes");
  // Not listed as used: the primitive reads as uncompressed, and its accessors have no data.
  expectRefused(s.file([&](json& d) {
    d.erase("extensionsUsed");
    d.erase("extensionsRequired");
  }),
                "invalid bufferView");
}

TEST(DracoCompression, LinesAndPointsAreLeftOut) {
  const DracoSphere s(true);
  const Scene scene = load(s.file([](json& d) { d["meshes"][0]["primitives"][0]["mode"] = 1; }));
  EXPECT_EQ(scene.worldGeometry().triangleCount(), 0u);
}

}  // namespace
}  // namespace aof
