#include "base/gltf_draco.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/gltf_container.h"

namespace aof {
namespace {

using nlohmann::json;

constexpr const char* kExtension = "KHR_draco_mesh_compression";

class Decoder {
 public:
  Decoder(std::span<const unsigned char> glb, size_t sourceBytes, const std::string& displayName)
      : name_(displayName), sourceBytes_(sourceBytes) {
    const GltfChunks chunks = gltfChunks(std::as_bytes(glb), displayName);
    doc_ = json::parse(chunks.json, nullptr, false);
    if (!doc_.is_object()) fail("malformed glTF: its JSON cannot be parsed");
    const auto* bin = reinterpret_cast<const unsigned char*>(chunks.bin.data());
    bin_.assign(bin, bin + chunks.bin.size());
    sourceBin_ = bin_.size();
  }

  bool usesExtension() const { return listsExtension(doc_, kExtension); }

  std::vector<unsigned char> decodedGlb() {
    try {
      return rewritten();
    } catch (const json::exception& e) {
      fail(std::string("malformed glTF: ") + e.what());
    }
  }

 private:
  std::vector<unsigned char> rewritten() {
    if (doc_.contains("meshes")) {
      if (!doc_["meshes"].is_array()) fail("meshes is not an array");
      for (size_t m = 0; m < doc_["meshes"].size(); ++m) {
        json& mesh = doc_["meshes"][m];
        if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
          continue;  // the reader proper names what is wrong
        for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
          json& primitive = mesh["primitives"][p];
          if (primitive.is_object() && primitive.contains("extensions") &&
              primitive["extensions"].is_object() && primitive["extensions"].contains(kExtension))
            decodePrimitive(primitive,
                            "mesh " + std::to_string(m) + " primitive " + std::to_string(p));
        }
      }
    }
    unlistExtension(doc_, kExtension);
    if (bin_.empty()) bin_.assign(4, 0);
    doc_["buffers"] = json::array({json{{"byteLength", bin_.size()}}});
    return glbFile(doc_.dump(), bin_, name_ + ": " + kExtension);
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw Error(name_ + ": " + kExtension + ": " + why);
  }

  static std::optional<size_t> index(const json& o, const char* key) {
    if (!o.contains(key) || !o[key].is_number_integer() || o[key].get<int64_t>() < 0)
      return std::nullopt;
    return static_cast<size_t>(o[key].get<int64_t>());
  }

  static int componentsOf(const json& accessor) {
    if (!accessor.contains("type") || !accessor["type"].is_string()) return 0;
    const std::string type = accessor["type"].get<std::string>();
    return type == "SCALAR" ? 1 : type == "VEC2" ? 2 : type == "VEC3" ? 3 : type == "VEC4" ? 4 : 0;
  }

  json& accessor(size_t i, const std::string& who) {
    if (!doc_.contains("accessors") || !doc_["accessors"].is_array() ||
        i >= doc_["accessors"].size() || !doc_["accessors"][i].is_object())
      fail(who + " refers to accessor " + std::to_string(i) + ", which does not exist");
    return doc_["accessors"][i];
  }

  // Fails unless `count` more decoded values of `size` bytes fit. Draco packs a regular grid
  // into well under a byte per triangle (about 720:1 decoded, measured at 11 bits); a
  // primitive that claims far more only asks for memory. (Draco's own mesh is allocated by its
  // decoder before this can look.)
  void checkRoom(size_t count, size_t size, const std::string& who) const {
    const size_t room = std::min(kMaxBin, sourceBin_ + 1024 * sourceBytes_ + (size_t{1} << 24));
    if (count > room / size || bin_.size() + 16 + count * size > room)
      fail(who + " decodes to more than 1024 times the bytes of the file and its buffers (this " +
           "loader's limit)");
  }

  // `bytes` appended as a new bufferView; its index.
  size_t appendView(const void* bytes, size_t length, const std::string& who) {
    checkRoom(length, 1, who);
    while (bin_.size() % 16 != 0) bin_.push_back(0);
    const size_t offset = bin_.size();
    const auto* b = static_cast<const unsigned char*>(bytes);
    bin_.insert(bin_.end(), b, b + length);
    doc_["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}});
    return doc_["bufferViews"].size() - 1;
  }

  // A copy of accessor `from` reading `view` as `componentType` (a primitive's own, so that
  // accessors two primitives share are not rewritten under the other).
  size_t appendAccessor(const json& from, size_t view, int componentType, size_t count) {
    json a = from;
    for (const char* key : {"byteOffset", "normalized", "sparse"}) a.erase(key);
    a["bufferView"] = view;
    a["componentType"] = componentType;
    a["count"] = count;
    doc_["accessors"].push_back(a);
    return doc_["accessors"].size() - 1;
  }

  void decodePrimitive(json& primitive, const std::string& who) {
    const json ext = primitive["extensions"][kExtension];
    primitive["extensions"].erase(kExtension);
    if (primitive["extensions"].empty()) primitive.erase("extensions");
    const std::optional<size_t> mode = primitive.contains("mode") ? index(primitive, "mode") : 4;
    if (!mode) fail(who + ": mode is not a non-negative integer");
    if (mode != 4 && mode != 5 && mode != 6) {
      // Points and lines cast no occlusion: left undecoded, without the indices that have no
      // data.
      primitive.erase("indices");
      return;
    }
    if (!ext.is_object()) fail(who + ": the extension is not an object");
    const std::optional<size_t> viewIndex = index(ext, "bufferView");
    if (!viewIndex || !doc_.contains("bufferViews") || !doc_["bufferViews"].is_array() ||
        *viewIndex >= doc_["bufferViews"].size())
      fail(who + " has no valid bufferView");
    const json& view = doc_["bufferViews"][*viewIndex];
    const std::optional<size_t> offset =
        view.contains("byteOffset") ? index(view, "byteOffset") : std::optional<size_t>(0);
    const std::optional<size_t> length = index(view, "byteLength");
    if (!offset || !length || *offset > sourceBin_ || *length > sourceBin_ - *offset)
      fail(who + ": bufferView " + std::to_string(*viewIndex) + " runs past the end of the file");
    if (!ext.contains("attributes") || !ext["attributes"].is_object())
      fail(who + " has no attributes");
    if (!primitive.contains("attributes") || !primitive["attributes"].is_object())
      fail(who + " has no attributes of its own");

    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bin_.data() + *offset), *length);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
      fail(who + ": the compressed data is corrupt (Draco: " + decoded.status().error_msg_string() +
           ")");
    const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
    const size_t points = mesh->num_points(), faces = mesh->num_faces();
    if (points > std::numeric_limits<uint32_t>::max()) fail(who + " has too many points");

    for (const auto& [name, id] : ext["attributes"].items()) {
      const std::string role = who + " " + name;
      if (!id.is_number_integer() || id.get<int64_t>() < 0 ||
          id.get<int64_t>() > std::numeric_limits<uint32_t>::max())
        fail(role + ": the Draco attribute id is not an integer");
      const draco::PointAttribute* attribute =
          mesh->GetAttributeByUniqueId(static_cast<uint32_t>(id.get<int64_t>()));
      if (!attribute) fail(role + ": the bitstream has no attribute " + id.dump());
      const std::optional<size_t> target = index(primitive["attributes"], name.c_str());
      if (!target) fail(role + " is compressed but not among the primitive's attributes");
      const json& from = accessor(*target, role);
      const int components = componentsOf(from);
      if (components == 0 || components != attribute->num_components())
        fail(role + ": the accessor's type does not match the " +
             std::to_string(attribute->num_components()) + " components in the bitstream");
      if (index(from, "count") != points)
        fail(role + ": the accessor's count differs from the " + std::to_string(points) +
             " points in the bitstream");
      checkRoom(points, components * sizeof(float), role);
      std::vector<float> values(points * components);
      for (size_t i = 0; i < points; ++i) {
        const draco::AttributeValueIndex v =
            attribute->mapped_index(draco::PointIndex(static_cast<uint32_t>(i)));
        if (v.value() >= attribute->size() ||
            !attribute->ConvertValue<float>(v, static_cast<int8_t>(components),
                                            values.data() + i * components))
          fail(role + ": point " + std::to_string(i) + " has no value in the bitstream");
      }
      const size_t newView = appendView(values.data(), values.size() * sizeof(float), role);
      primitive["attributes"][name] = appendAccessor(from, newView, 5126, points);  // FLOAT
    }

    checkRoom(faces, 3 * sizeof(uint32_t), who + " indices");
    std::vector<uint32_t> indices(3 * faces);
    for (size_t f = 0; f < faces; ++f) {
      const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(static_cast<uint32_t>(f)));
      for (int k = 0; k < 3; ++k) {
        if (face[k].value() >= points)
          fail(who + ": triangle " + std::to_string(f) + " names a point that does not exist");
        indices[3 * f + k] = face[k].value();
      }
    }
    const size_t newView = appendView(indices.data(), indices.size() * 4, who + " indices");
    if (primitive.contains("indices") && !index(primitive, "indices"))
      fail(who + ": indices is not an accessor index");
    const json from = primitive.contains("indices") ? accessor(*index(primitive, "indices"), who)
                                                    : json{{"type", "SCALAR"}};
    if (primitive.contains("indices") && index(from, "count") != indices.size())
      fail(who + ": the indices accessor's count differs from the " +
           std::to_string(indices.size()) + " indices in the bitstream");
    primitive["indices"] = appendAccessor(from, newView, 5125, indices.size());  // UNSIGNED_INT
    primitive["mode"] = 4;  // Draco decodes triangle lists
  }

  static constexpr size_t kMaxBin = std::numeric_limits<uint32_t>::max() / 2;  // GLB: 32 bits

  std::string name_;
  size_t sourceBytes_;
  json doc_;
  std::vector<unsigned char> bin_;
  size_t sourceBin_ = 0;
};

}  // namespace

std::optional<std::vector<unsigned char>> decodeDracoCompression(std::span<const unsigned char> glb,
                                                                 size_t sourceBytes,
                                                                 const std::string& displayName) {
  const std::string_view text(reinterpret_cast<const char*>(glb.data()), glb.size());
  if (text.find(kExtension) == std::string_view::npos) return std::nullopt;
  Decoder decoder(glb, sourceBytes, displayName);
  if (!decoder.usesExtension()) return std::nullopt;
  return decoder.decodedGlb();
}

}  // namespace aof
