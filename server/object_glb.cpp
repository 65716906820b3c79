#include "server/object_glb.h"

#include <cstring>

#include <nlohmann/json.hpp>

#include "base/manifest.h"

namespace aof::server {
namespace {

void appendU32(std::string& out, uint32_t v) {
  out.append(reinterpret_cast<const char*>(&v), 4);
}

template <class T>
void appendRaw(std::string& out, const std::vector<T>& v) {
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

}  // namespace

std::string objectGlb(const bake::ObjectPlan& plan) {
  const TriangleMesh& m = plan.geometry;
  std::vector<glm::vec3> normals = m.normals;
  if (normals.size() != m.positions.size()) normals.assign(m.positions.size(), glm::vec3(0, 0, 1));

  std::string bin;
  appendRaw(bin, m.positions);
  const size_t normalsOffset = bin.size();
  appendRaw(bin, normals);
  const size_t indicesOffset = bin.size();
  appendRaw(bin, m.indices);
  while (bin.size() % 4) bin.push_back('\0');

  glm::vec3 lo(0.0f), hi(0.0f);
  if (!m.positions.empty()) lo = hi = m.positions[0];
  for (const glm::vec3& p : m.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  using nlohmann::json;
  const size_t n = m.positions.size();
  const json doc = {
      {"asset",
       {{"version", "2.0"}, {"generator", "aofield " + toolVersion() + " (bake --server)"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"name", plan.name}, {"mesh", 0}}}},
      {"meshes",
       {{{"primitives",
          {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}, {"mode", 4}}}}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", n},
         {"type", "VEC3"},
         {"min", {lo.x, lo.y, lo.z}},
         {"max", {hi.x, hi.y, hi.z}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
        {{"bufferView", 2},
         {"componentType", 5125},
         {"count", m.indices.size()},
         {"type", "SCALAR"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", normalsOffset}},
        {{"buffer", 0},
         {"byteOffset", normalsOffset},
         {"byteLength", indicesOffset - normalsOffset}},
        {{"buffer", 0}, {"byteOffset", indicesOffset}, {"byteLength", m.indices.size() * 4}}}},
      {"buffers", {{{"byteLength", bin.size()}}}}};
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');

  std::string glb;
  glb.append("glTF", 4);
  appendU32(glb, 2);
  appendU32(glb, static_cast<uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
  appendU32(glb, static_cast<uint32_t>(text.size()));
  appendU32(glb, 0x4E4F534Au);  // JSON
  glb += text;
  appendU32(glb, static_cast<uint32_t>(bin.size()));
  appendU32(glb, 0x004E4942u);  // BIN
  glb += bin;
  return glb;
}

}  // namespace aof::server
