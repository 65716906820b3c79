#include "base/scene.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include "base/tinygltf_config.h"

#include "base/error.h"
#include "base/gltf_container.h"
#include "base/gltf_draco.h"
#include "base/gltf_meshopt.h"
#include "base/hash.h"

namespace aof {
namespace {

using nlohmann::json;

// More elements than this in an accessor without a bufferView (sparse values over zeros) is
// refused: such an accessor costs the file nothing per element (16 M elements: 512 MiB of
// VEC4 doubles).
constexpr size_t kMaxSparseOnlyCount = size_t{1} << 24;

constexpr size_t kMaxJsonDepth = 256;

class Loader {
 public:
  Loader(const tinygltf::Model& model, std::string file) : m_(model), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& what) const { throw Error(file_ + ": " + what); }

  // Reads `count` elements of `components` values each from an accessor, as doubles.
  std::vector<double> readAccessor(int index, int components, const std::string& role) const {
    if (index < 0 || index >= static_cast<int>(m_.accessors.size()))
      fail(role + " refers to accessor " + std::to_string(index) + ", which does not exist");
    const tinygltf::Accessor& a = m_.accessors[index];
    const std::string where = "accessor " + std::to_string(index) + " (" + role + ")";
    const int type = tinygltf::GetNumComponentsInType(a.type);
    if (type != components)
      fail(where + " has " + std::to_string(type) + " components, expected " +
           std::to_string(components));
    const int csize = tinygltf::GetComponentSizeInBytes(a.componentType);
    if (csize <= 0)
      fail(where + " has an unknown component type " + std::to_string(a.componentType));
    const size_t count = a.count;
    if (count > (size_t{1} << 31))
      fail(where + " has an implausible count " + std::to_string(count));
    // An accessor backed by a bufferView holds its bytes in the file (checked before anything
    // is allocated); one made of sparse values alone costs the file nothing per element.
    if (a.bufferView < 0 && count > kMaxSparseOnlyCount)
      fail(where + " has no bufferView and " + std::to_string(count) + " elements, more than " +
           std::to_string(kMaxSparseOnlyCount));
    const size_t elementSize = static_cast<size_t>(csize) * components;
    const unsigned char* base =
        a.bufferView >= 0 ? viewBytes(a.bufferView, a.byteOffset, count, elementSize, where)
                          : nullptr;
    std::vector<double> out(count * components, 0.0);
    if (base) {
      const tinygltf::BufferView& v = m_.bufferViews[a.bufferView];
      const size_t stride = v.byteStride ? v.byteStride : elementSize;
      for (size_t i = 0; i < count; ++i)
        for (int c = 0; c < components; ++c)
          out[i * components + c] =
              component(base + i * stride + c * csize, a.componentType, a.normalized);
    } else if (!a.sparse.isSparse) {
      fail(where + " has no bufferView (compressed or missing data is not supported)");
    }
    if (a.sparse.isSparse) {
      const size_t n = a.sparse.count;
      if (n > count) fail(where + " has more sparse entries than elements");
      const int indexType = a.sparse.indices.componentType;
      if (indexType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          indexType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          indexType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(where + " has sparse indices that are not unsigned integers");
      const int isize = tinygltf::GetComponentSizeInBytes(indexType);
      const unsigned char* ib = viewBytes(a.sparse.indices.bufferView, a.sparse.indices.byteOffset,
                                          n, isize, where + " sparse indices");
      const unsigned char* vb = viewBytes(a.sparse.values.bufferView, a.sparse.values.byteOffset, n,
                                          elementSize, where + " sparse values");
      for (size_t k = 0; k < n; ++k) {
        const double idx = component(ib + k * isize, indexType, false);  // < 2^32, exact
        if (!(idx < static_cast<double>(count)))
          fail(where + " sparse index " + std::to_string(static_cast<uint64_t>(idx)) +
               " is out of range");
        const size_t i = static_cast<size_t>(idx);
        for (int c = 0; c < components; ++c)
          out[i * components + c] =
              component(vb + k * elementSize + c * csize, a.componentType, a.normalized);
      }
    }
    return out;
  }

  // The element count of an accessor, without reading it.
  size_t accessorCount(int index, const std::string& role) const {
    if (index < 0 || index >= static_cast<int>(m_.accessors.size()))
      fail(role + " refers to accessor " + std::to_string(index) + ", which does not exist");
    return m_.accessors[index].count;
  }

  std::vector<uint32_t> readIndices(int index, size_t vertexCount, const std::string& role) const {
    const tinygltf::Accessor& a = m_.accessors.at(index);
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      fail("accessor " + std::to_string(index) + " (" + role + ") must hold unsigned integers");
    std::vector<double> raw = readAccessor(index, 1, role);
    std::vector<uint32_t> out(raw.size());
    for (size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] >= static_cast<double>(vertexCount))
        fail(role + ": index " + std::to_string(static_cast<unsigned long long>(raw[i])) +
             " at position " + std::to_string(i) + " is out of range (" +
             std::to_string(vertexCount) + " vertices)");
      out[i] = static_cast<uint32_t>(raw[i]);
    }
    return out;
  }

 private:
  const unsigned char* viewBytes(int viewIndex, size_t offset, size_t count, size_t elementSize,
                                 const std::string& where) const {
    if (viewIndex < 0 || viewIndex >= static_cast<int>(m_.bufferViews.size()))
      fail(where + " refers to bufferView " + std::to_string(viewIndex) + ", which does not exist");
    const tinygltf::BufferView& v = m_.bufferViews[viewIndex];
    if (v.buffer < 0 || v.buffer >= static_cast<int>(m_.buffers.size()))
      fail("bufferView " + std::to_string(viewIndex) + " refers to a missing buffer");
    const std::vector<unsigned char>& data = m_.buffers[v.buffer].data;
    const size_t stride = v.byteStride ? v.byteStride : elementSize;
    if (v.byteStride && v.byteStride < elementSize)
      fail("bufferView " + std::to_string(viewIndex) + " has a stride smaller than its elements");
    // offset + stride (count - 1) + elementSize <= byteLength, without overflow.
    const bool fits =
        count == 0 || (offset <= v.byteLength && elementSize <= v.byteLength - offset &&
                       count - 1 <= (v.byteLength - offset - elementSize) / stride);
    if (!fits || v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
      fail(where + " reads past the end of bufferView " + std::to_string(viewIndex) +
           " or its buffer");
    return data.data() + v.byteOffset + offset;
  }

  static double component(const unsigned char* p, int type, bool normalized) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p, 4);
        return f;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        std::memcpy(&v, p, 4);
        return normalized ? v / 4294967295.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_INT: {
        int32_t v;
        std::memcpy(&v, p, 4);
        return v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v = static_cast<int8_t>(*p);
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_DOUBLE: {
        double d;
        std::memcpy(&d, p, 8);
        return d;
      }
    }
    return 0.0;
  }

  const tinygltf::Model& m_;
  std::string file_;
};

glm::dmat4 localTransform(const tinygltf::Node& n, const Loader& L, const std::string& label) {
  if (n.matrix.size() == 16) {
    glm::dmat4 m = glm::make_mat4(n.matrix.data());  // glTF stores column-major, as glm
    if (!isFinite(m)) L.fail(label + " has a non-finite matrix");
    return m;
  }
  if (!n.matrix.empty())
    L.fail(label + " has a matrix with " + std::to_string(n.matrix.size()) + " values");
  glm::dmat4 t(1.0), r(1.0), s(1.0);
  if (!n.translation.empty()) {
    if (n.translation.size() != 3) L.fail(label + " translation must have 3 values");
    t = glm::translate(glm::dmat4(1.0),
                       glm::dvec3(n.translation[0], n.translation[1], n.translation[2]));
  }
  if (!n.rotation.empty()) {
    if (n.rotation.size() != 4) L.fail(label + " rotation must have 4 values");
    glm::dquat q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    const double len = glm::length(q);
    if (!(len > 1e-12) || !std::isfinite(len))
      L.fail(label + " has a zero or non-finite rotation quaternion");
    r = glm::mat4_cast(q / len);
  }
  if (!n.scale.empty()) {
    if (n.scale.size() != 3) L.fail(label + " scale must have 3 values");
    s = glm::scale(glm::dmat4(1.0), glm::dvec3(n.scale[0], n.scale[1], n.scale[2]));
  }
  glm::dmat4 m = t * r * s;
  if (!isFinite(m)) L.fail(label + " has a non-finite transform");
  return m;
}

constexpr size_t kMaxInstances = size_t{1} << 20;  // in a scene: 128 MiB of transforms

// EXT_mesh_gpu_instancing (KhronosGroup/glTF, extensions/2.0/Vendor/EXT_mesh_gpu_instancing):
// one transform T * R * S per instance, in the node's space, from accessors of one count
// (any component type the reader takes, so KHR_mesh_quantization's normalised rotations and
// integer translations read too); attributes named with a leading underscore are the
// application's own and only count. Unset when the node does not use the extension or has no
// mesh (the extension instances a mesh). `instancesLeft`, the scene's budget, is charged.
std::optional<std::vector<glm::dmat4>> instanceTransforms(const tinygltf::Node& n, const Loader& L,
                                                          const std::string& label,
                                                          size_t& instancesLeft) {
  if (n.mesh < 0 || n.extensions.count("EXT_mesh_gpu_instancing") == 0) return std::nullopt;
  const json extensions = json::parse(n.extensions_json_string, nullptr, false);
  const std::string where = label + " EXT_mesh_gpu_instancing";
  if (!extensions.is_object() || !extensions.contains("EXT_mesh_gpu_instancing") ||
      !extensions["EXT_mesh_gpu_instancing"].is_object())
    L.fail(where + " is not an object");
  const json& ext = extensions["EXT_mesh_gpu_instancing"];
  if (!ext.contains("attributes") || !ext["attributes"].is_object() || ext["attributes"].empty())
    L.fail(where + " has no attributes");
  std::optional<size_t> count;
  std::vector<double> translation, rotation, scale;
  for (const auto& [name, value] : ext["attributes"].items()) {
    if (!value.is_number_integer() || value.get<int64_t>() < 0 ||
        value.get<int64_t>() > std::numeric_limits<int>::max())
      L.fail(where + " attribute " + name + " is not an accessor index");
    const int accessor = static_cast<int>(value.get<int64_t>());
    const std::string role = where + " " + name;
    int components = name == "TRANSLATION" || name == "SCALE" ? 3 : name == "ROTATION" ? 4 : 0;
    if (components == 0 && name.rfind('_', 0) != 0)
      L.fail(where + " has the unknown attribute " + name);
    const size_t n = L.accessorCount(accessor, role);
    if (n > instancesLeft)
      L.fail(where + ": the scene has more than " + std::to_string(kMaxInstances) + " instances");
    if (count && *count != n)
      L.fail(where + ": attribute " + name + " has " + std::to_string(n) +
             " instances where another has " + std::to_string(*count));
    count = n;
    if (components == 0) continue;  // the application's own: read by it, not here
    std::vector<double> values = L.readAccessor(accessor, components, role);
    for (double v : values)
      if (!std::isfinite(v) || std::abs(v) > 1e30)
        L.fail(role + " holds a non-finite or implausibly large (> 1e30) value");
    if (name == "TRANSLATION") translation = std::move(values);
    if (name == "ROTATION") rotation = std::move(values);
    if (name == "SCALE") scale = std::move(values);
  }
  instancesLeft -= *count;
  std::vector<glm::dmat4> out(*count, glm::dmat4(1.0));
  for (size_t i = 0; i < *count; ++i) {
    glm::dmat4& m = out[i];
    if (!translation.empty())
      m = glm::translate(
          m, glm::dvec3(translation[3 * i], translation[3 * i + 1], translation[3 * i + 2]));
    if (!rotation.empty()) {
      const glm::dquat q(rotation[4 * i + 3], rotation[4 * i], rotation[4 * i + 1],
                         rotation[4 * i + 2]);
      const double len = glm::length(q);
      if (!(len > 1e-12) || !std::isfinite(len))
        L.fail(where + " ROTATION of instance " + std::to_string(i) + " is zero or not finite");
      m = m * glm::mat4_cast(q / len);
    }
    if (!scale.empty())
      m = glm::scale(m, glm::dvec3(scale[3 * i], scale[3 * i + 1], scale[3 * i + 2]));
    if (!isFinite(m))
      L.fail(where + ": instance " + std::to_string(i) + " has a non-finite transform");
  }
  return out;
}

// extras.aofield may arrive as an object or, from some exporters, as a JSON string.
std::optional<json> extrasEntry(const json& extras, const char* key) {
  if (!extras.is_object() || !extras.contains(key)) return std::nullopt;
  json v = extras[key];
  if (v.is_string()) {
    json parsed = json::parse(v.get<std::string>(), nullptr, false);
    if (!parsed.is_discarded()) v = parsed;
  }
  if (v.is_null()) return std::nullopt;
  if (v.is_boolean()) return v.get<bool>() ? std::optional<json>(json::object()) : std::nullopt;
  return v;
}

template <int N>
std::optional<glm::vec<N, int>> intVector(const json& o, const char* key, const std::string& where,
                                          const Loader& L) {
  if (!o.contains(key)) return std::nullopt;
  const json& v = o[key];
  if (!v.is_array() || v.size() != N)
    L.fail(where + "." + key + " must be an array of " + std::to_string(N) + " integers");
  glm::vec<N, int> out;
  for (int i = 0; i < N; ++i) {
    if (!v[i].is_number())
      L.fail(where + "." + key + " must be an array of " + std::to_string(N) + " integers");
    const double d = v[i].get<double>();
    if (d != std::floor(d) || std::abs(d) > 1e6) L.fail(where + "." + key + " must hold integers");
    out[i] = static_cast<int>(d);
  }
  return out;
}

std::optional<double> number(const json& o, const char* key, const std::string& where,
                             const Loader& L) {
  if (!o.contains(key)) return std::nullopt;
  if (!o[key].is_number() || !std::isfinite(o[key].get<double>()))
    L.fail(where + "." + key + " must be a finite number");
  return o[key].get<double>();
}

// One vertex per triangle corner, each with its face's normal.
TriangleMesh withFlatNormals(const TriangleMesh& m) {
  TriangleMesh out;
  for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::dvec3 a(m.positions[m.indices[t]]), b(m.positions[m.indices[t + 1]]),
        c(m.positions[m.indices[t + 2]]);
    const glm::dvec3 cr = glm::cross(b - a, c - a);
    const double len = glm::length(cr);
    const glm::vec3 n = len > 0 ? glm::vec3(cr / len) : glm::vec3(0);
    for (int k = 0; k < 3; ++k) {
      out.indices.push_back(static_cast<uint32_t>(out.positions.size()));
      out.positions.push_back(m.positions[m.indices[t + k]]);
      out.normals.push_back(n);
    }
  }
  return out;
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open file (" + std::strerror(errno) + ")");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(path.string() + ": read error");
  return bytes;
}

// tinygltf's own file callbacks open a file to see whether it exists, which blocks on a FIFO,
// and size it by seeking to its end: a directory's or a device's "size" then came out as
// 2^63 - 1 bytes and was allocated (tests/fuzz/fuzz_scene found a buffer URI resolving to
// "/"). These look without opening, and read only a regular file no larger than a glTF file
// may be.
bool bufferFileExists(const std::string& path, void*) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

bool readBufferFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                    void*) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  const auto fail = [&](const std::string& why) {
    if (err) *err += "buffer file " + path + ": " + why + "\n";
    return false;
  };
  if (ec || !std::filesystem::exists(status)) return fail("no such file");
  if (!std::filesystem::is_regular_file(status)) return fail("not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return fail("cannot read its size");
  if (size > std::numeric_limits<unsigned int>::max()) return fail("larger than 4 GiB");
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open it");
  out->resize(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(out->data()), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) return fail("read error");
  return true;
}

// Whether the occlusion of a file that requires `ext` is what this loader reads from it:
// appearance (materials, textures, lights) casts none, and KHR_mesh_quantization's integer
// positions are read like any accessor (its scales live in the node transforms), and
// EXT_mesh_gpu_instancing's copies are made below (EXT_meshopt_compression and
// KHR_draco_mesh_compression are decoded before tinygltf reads the file).  Geometry this
// loader cannot decode (KHR_meshopt_compression, not yet ratified) is refused rather than
// baked wrong.
bool readsWithout(const std::string& ext) {
  for (const char* prefix : {"KHR_materials_", "KHR_texture_", "EXT_texture_", "MSFT_texture_"})
    if (ext.rfind(prefix, 0) == 0) return true;
  return ext == "KHR_mesh_quantization" || ext == "EXT_mesh_gpu_instancing" ||
         ext == "KHR_lights_punctual" || ext == "KHR_xmp_json_ld" ||
         ext == "EXT_lights_image_based";
}

// tinygltf cannot read EXT_meshopt_compression's fallback buffers, and is built without
// Draco: a file that uses either is decoded first, into a plain GLB (nullopt: neither used).
std::optional<std::vector<unsigned char>> decodedGeometry(std::span<const std::byte> bytes,
                                                          const std::string& displayName,
                                                          const std::string& baseDir) {
  const BufferFileReader read = [](std::vector<unsigned char>* out, std::string* why,
                                   const std::string& path) {
    return readBufferFile(out, why, path, nullptr);
  };
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (text.find("KHR_draco_mesh_compression") != std::string_view::npos) {
    const SingleBufferGlb single = singleBufferGlb(bytes, displayName, baseDir, read);
    if (auto draco = decodeDracoCompression(single.glb, single.sourceBytes, displayName))
      return draco;
  }
  return decodeMeshoptCompression(bytes, displayName, baseDir, read);
}

// What morph targets may cost: displacements stored (per target with a POSITION, one per
// vertex of its mesh) and applied (per posing node, target of non-zero weight and vertex),
// counted over the whole file.  A target may reuse another's accessor, and an accessor
// without a bufferView costs the file nothing, so only a count bounds them.
struct PosingBudget {
  static constexpr size_t kMaxStored = size_t{1} << 24, kMaxApplied = size_t{1} << 28;
  size_t stored = 0, applied = 0;
};

void spend(size_t& spent, size_t amount, size_t limit, const Loader& L, const std::string& what) {
  if (amount > limit - spent)
    L.fail("the file's morph targets " + what + " more than " + std::to_string(limit) +
           " displacements (this loader's limit)");
  spent += amount;
}

// A primitive's morph targets: per target, each of its `n` vertices' POSITION displacement
// (empty for a target without POSITION).
std::vector<std::vector<glm::vec3>> readMorphTargets(const tinygltf::Primitive& p, size_t n,
                                                     const Loader& L, const std::string& role,
                                                     PosingBudget& budget) {
  std::vector<std::vector<glm::vec3>> targets(p.targets.size());
  size_t given = 0;
  for (const auto& target : p.targets) given += target.count("POSITION");
  // Before anything is read (the mesh's copy, made next, is what spends the budget).
  size_t wouldHold = budget.stored;
  spend(wouldHold, given * n, PosingBudget::kMaxStored, L, "hold");
  for (size_t t = 0; t < p.targets.size(); ++t) {
    const auto pos = p.targets[t].find("POSITION");
    if (pos == p.targets[t].end()) continue;
    const std::string who = role + " morph target " + std::to_string(t) + " POSITION";
    if (L.accessorCount(pos->second, who) != n)
      L.fail(who + " has " + std::to_string(L.accessorCount(pos->second, who)) +
             " elements, not one per vertex (" + std::to_string(n) + ")");
    const std::vector<double> d = L.readAccessor(pos->second, 3, who);
    targets[t].resize(n);
    for (size_t i = 0; i < n; ++i) {
      const glm::dvec3 v(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
      if (!std::isfinite(v.x + v.y + v.z) || glm::length(v) > 1e30)
        L.fail(who + " holds a non-finite or implausibly large value at vertex " +
               std::to_string(i));
      targets[t][i] = glm::vec3(v);
    }
  }
  return targets;
}

// A primitive's skin influences (JOINTS_n with WEIGHTS_n, n = 0, 1, ...): per vertex, those of
// weight > 0; empty when it has none.
std::vector<std::vector<SkinInfluence>> readSkinInfluences(const tinygltf::Primitive& p, size_t n,
                                                           const Loader& L,
                                                           const std::string& role) {
  constexpr int kMaxSets = 8;
  std::vector<std::vector<SkinInfluence>> out;
  for (int set = 0;; ++set) {
    const std::string js = "JOINTS_" + std::to_string(set), ws = "WEIGHTS_" + std::to_string(set);
    const auto j = p.attributes.find(js), w = p.attributes.find(ws);
    if (j == p.attributes.end() && w == p.attributes.end()) break;
    if (j == p.attributes.end() || w == p.attributes.end())
      L.fail(role + " has " +
             (j == p.attributes.end() ? ws + " without " + js : js + " without " + ws));
    if (set == kMaxSets)
      L.fail(role + " has more than " + std::to_string(kMaxSets) + " sets of JOINTS_n");
    for (const auto& [name, index] : {*j, *w})
      if (L.accessorCount(index, role + " " + name) != n)
        L.fail(role + " " + name + " has " +
               std::to_string(L.accessorCount(index, role + " " + name)) +
               " elements, not one per vertex (" + std::to_string(n) + ")");
    const std::vector<double> joints = L.readAccessor(j->second, 4, role + " " + js);
    const std::vector<double> weights = L.readAccessor(w->second, 4, role + " " + ws);
    out.resize(n);
    for (size_t i = 0; i < 4 * n; ++i) {
      if (!(weights[i] >= 0.0) || !std::isfinite(weights[i]))
        L.fail(role + " " + ws + " holds a negative or non-finite weight at vertex " +
               std::to_string(i / 4));
      if (!(joints[i] >= 0.0 && joints[i] < 4294967296.0 && joints[i] == std::floor(joints[i])))
        L.fail(role + " " + js + " holds a joint that is not an unsigned integer at vertex " +
               std::to_string(i / 4));
      if (weights[i] > 0.0)
        out[i / 4].push_back({static_cast<uint32_t>(joints[i]), static_cast<float>(weights[i])});
    }
  }
  return out;
}

// Appends a primitive's morph and skin data to its mesh for the vertices it adds, each taken
// from the primitive's vertex `source[k]`.
// A target no primitive gives a POSITION stays empty; one that some do is zero for the rest.
void appendPosingData(Mesh& mesh, const std::vector<uint32_t>& source,
                      const std::vector<std::vector<glm::vec3>>& targets,
                      const std::vector<std::vector<SkinInfluence>>& skin, PosingBudget& budget,
                      const Loader& L) {
  const size_t before = mesh.geometry.positions.size(), after = before + source.size();
  if (mesh.targets.size() < targets.size()) mesh.targets.resize(targets.size());
  for (size_t t = 0; t < mesh.targets.size(); ++t) {
    std::vector<glm::vec3>& d = mesh.targets[t];
    const bool given = t < targets.size() && !targets[t].empty();
    if (d.empty() && !given) continue;
    spend(budget.stored, after - d.size(), PosingBudget::kMaxStored, L, "hold");
    d.resize(after, glm::vec3(0.0f));
    if (given)
      for (size_t k = 0; k < source.size(); ++k) d[before + k] = targets[t][source[k]];
  }
  if (skin.empty() && mesh.influenceStart.empty()) return;
  if (mesh.influenceStart.empty()) mesh.influenceStart.assign(before + 1, 0u);
  for (size_t k = 0; k < source.size(); ++k) {
    if (!skin.empty())
      for (const SkinInfluence& i : skin[source[k]]) mesh.influences.push_back(i);
    mesh.influenceStart.push_back(static_cast<uint32_t>(mesh.influences.size()));
  }
}

// Per node, the transform of its space to the root of its tree (the product of the locals
// above it), for every node, in a scene or not; each once, without recursion. Refuses a
// cycle, and trees deeper than kMaxNodeDepth (the walks over the tree recurse per level).
constexpr size_t kMaxNodeDepth = 1024;

std::vector<glm::dmat4> treeTransforms(const std::vector<Node>& nodes, const Loader& L) {
  std::vector<glm::dmat4> tree(nodes.size());
  std::vector<size_t> depth(nodes.size(), 0);  // 0: not yet known; a root has depth 1
  std::vector<int> chain;
  for (size_t start = 0; start < nodes.size(); ++start) {
    chain.clear();
    int i = static_cast<int>(start);
    for (; i >= 0 && depth[i] == 0; i = nodes[i].parent) {
      chain.push_back(i);
      if (chain.size() > nodes.size()) L.fail("the node graph has a cycle");
    }
    size_t d = i >= 0 ? depth[i] : 0;
    glm::dmat4 above = i >= 0 ? tree[i] : glm::dmat4(1.0);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      depth[*it] = ++d;
      if (d > kMaxNodeDepth)
        L.fail("node " + std::to_string(*it) + " lies more than " + std::to_string(kMaxNodeDepth) +
               " levels deep in the node tree (this loader's limit)");
      above = tree[*it] = above * nodes[*it].local;
    }
  }
  return tree;
}

// The node's mesh as it poses it, in the node's space: morph targets by the node's weights
// (or the mesh's), then the skin, whose joints replace the node's own transform (glTF 2.0
// 3.7.3.3: vertex = sum of weight * joint transform * inverse bind matrix * position, in
// world space), brought back into the node's space so that it is placed like any mesh.
// Weights are divided by their sum; a vertex without weight keeps the node's transform.
// nullopt when the node poses nothing.
std::optional<TriangleMesh> posedMesh(const Mesh& mesh, const tinygltf::Node& gn,
                                      const std::vector<glm::dmat4>& tree, int node,
                                      const std::vector<glm::dmat4>* jointTransforms,
                                      PosingBudget& budget, const Loader& L,
                                      const std::string& label) {
  const std::vector<double>& weights = gn.weights.empty() ? mesh.weights : gn.weights;
  auto applies = [&](size_t t) {
    return t < weights.size() && weights[t] != 0.0 && !mesh.targets[t].empty();
  };
  bool morphs = false;
  for (size_t t = 0; t < mesh.targets.size(); ++t) morphs = morphs || applies(t);
  // A node whose transform is singular (a parent scaled to 0 hides its subtree) is drawn
  // through it, collapsed as its mesh would be unskinned: the posed mesh has no place in
  // its space.
  const glm::dmat4& nodeToWorld = tree[node];
  const glm::dmat4 worldToNode = glm::inverse(nodeToWorld);
  bool invertible = glm::determinant(nodeToWorld) != 0.0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) invertible = invertible && std::isfinite(worldToNode[c][r]);
  const bool skinned = jointTransforms && !mesh.influenceStart.empty() && invertible;
  if (!morphs && !skinned) return std::nullopt;
  TriangleMesh g = mesh.geometry;
  std::vector<glm::dvec3> p(g.positions.begin(), g.positions.end());
  if (morphs)
    for (size_t t = 0; t < mesh.targets.size(); ++t)
      if (applies(t)) {
        spend(budget.applied, p.size(), PosingBudget::kMaxApplied, L, "apply (node by node)");
        for (size_t v = 0; v < p.size(); ++v) p[v] += weights[t] * glm::dvec3(mesh.targets[t][v]);
      }
  if (skinned) {
    for (size_t v = 0; v < p.size(); ++v) {
      glm::dmat4 m(0.0);
      double sum = 0.0;
      for (uint32_t k = mesh.influenceStart[v]; k < mesh.influenceStart[v + 1]; ++k) {
        const SkinInfluence& i = mesh.influences[k];
        if (i.joint >= jointTransforms->size())
          L.fail(label + ": its mesh names joint " + std::to_string(i.joint) +
                 ", but its skin has " + std::to_string(jointTransforms->size()));
        m += static_cast<double>(i.weight) * (*jointTransforms)[i.joint];
        sum += i.weight;
      }
      m = sum > 0.0 ? worldToNode * (m / sum) : glm::dmat4(1.0);
      p[v] = glm::dvec3(m * glm::dvec4(p[v], 1.0));
      if (v < g.normals.size()) {
        const glm::dvec3 n = glm::transpose(glm::inverse(glm::dmat3(m))) * glm::dvec3(g.normals[v]);
        const double length = glm::length(n);
        g.normals[v] =
            std::isfinite(length) && length > 0.0 ? glm::vec3(n / length) : glm::vec3(0.0f);
      }
    }
  }
  for (size_t v = 0; v < p.size(); ++v) {
    if (!std::isfinite(p[v].x + p[v].y + p[v].z) || glm::length(p[v]) > 1e30)
      L.fail(label + ": its posed mesh (skin or morph targets) has a non-finite or implausibly " +
             "large position at vertex " + std::to_string(v));
    g.positions[v] = glm::vec3(p[v]);
  }
  return g;
}

}  // namespace

Scene Scene::load(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path.string() + ": no such file");
  if (std::filesystem::is_directory(path, ec))
    throw Error(path.string() + ": is a directory, not a glTF file");
  const std::string bytes = readFile(path);
  return loadFromMemory(std::as_bytes(std::span(bytes.data(), bytes.size())), path.string(),
                        path.parent_path());
}

Scene Scene::loadFromMemory(std::span<const std::byte> bytes, const std::string& displayName,
                            const std::filesystem::path& baseDir) {
  if (bytes.size() > std::numeric_limits<unsigned int>::max())
    throw Error(displayName + ": file too large");
  tinygltf::TinyGLTF gltf;
  gltf.SetStoreOriginalJSONForExtrasAndExtensions(true);
  gltf.SetFsCallbacks(tinygltf::FsCallbacks{&bufferFileExists, &tinygltf::ExpandFilePath,
                                            &readBufferFile, &tinygltf::WriteWholeFile, nullptr});
  gltf.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int,
                         const unsigned char*, int, void*) { return true; },
                      nullptr);
  tinygltf::Model model;
  std::string err, warn;
  // tinygltf turns extras into its own values, and the decoders copy and print the document,
  // each recursing once per level: a file nested deeper than any real one would overflow the
  // stack.
  if (jsonNestingDepth(gltfChunks(bytes, displayName).json) > kMaxJsonDepth)
    throw Error(displayName + ": malformed glTF: its JSON nests deeper than " +
                std::to_string(kMaxJsonDepth) + " levels");
  const std::string base = baseDir.empty() ? std::string(".") : baseDir.string();
  const std::optional<std::vector<unsigned char>> decoded =
      decodedGeometry(bytes, displayName, base);
  const std::span<const std::byte> input =
      decoded ? std::as_bytes(std::span(decoded->data(), decoded->size())) : bytes;
  if (input.size() > std::numeric_limits<unsigned int>::max())
    throw Error(displayName + ": file too large");
  const auto* data = reinterpret_cast<const unsigned char*>(input.data());
  const bool isGlb = input.size() >= 4 && std::memcmp(data, "glTF", 4) == 0;
  bool ok;
  try {
    if (isGlb) {
      ok = gltf.LoadBinaryFromMemory(&model, &err, &warn, data, static_cast<unsigned>(input.size()),
                                     base);
    } else {
      ok = gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                    static_cast<unsigned>(input.size()), base);
    }
  } catch (const std::exception& e) {
    // tinygltf indexes some inputs with at() (found by fuzz_scene: a GLB buffer without a
    // uri over an empty BIN chunk threw std::out_of_range).
    throw Error(displayName + ": malformed " + (isGlb ? "GLB" : "glTF") + ": " + e.what());
  }
  if (!ok) {
    std::string first = err.substr(0, err.find('\n'));
    if (first.empty()) first = "not a valid glTF 2.0 file";
    throw Error(displayName + ": malformed " + (isGlb ? "GLB" : "glTF") + ": " + first);
  }
  Loader L(model, displayName);
  if (model.asset.version.rfind("2.", 0) != 0)
    L.fail("asset.version is '" + model.asset.version + "', not 2.x");
  for (const std::string& ext : model.extensionsRequired)
    if (!readsWithout(ext)) L.fail("requires the unsupported extension " + ext);

  Scene scene;
  scene.displayName_ = displayName;
  {
    Sha256 h;
    h.update(bytes);
    for (const tinygltf::Buffer& b : model.buffers)
      h.update(std::as_bytes(std::span(b.data.data(), b.data.size())));
    scene.contentHash_ = h.hex();
  }

  PosingBudget posingBudget;
  // Meshes: every triangle primitive merged, validated.
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    const tinygltf::Mesh& gm = model.meshes[mi];
    Mesh mesh;
    mesh.name = gm.name.empty() ? "mesh" + std::to_string(mi) : gm.name;
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
      const tinygltf::Primitive& p = gm.primitives[pi];
      const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          mode != TINYGLTF_MODE_TRIANGLE_FAN)
        continue;  // points and lines cast no occlusion
      const std::string role = "mesh '" + mesh.name + "' primitive " + std::to_string(pi);
      auto pos = p.attributes.find("POSITION");
      if (pos == p.attributes.end()) L.fail(role + " has no POSITION attribute");
      std::vector<double> xyz = L.readAccessor(pos->second, 3, role + " POSITION");
      const size_t n = xyz.size() / 3;
      for (size_t i = 0; i < xyz.size(); ++i)
        if (!std::isfinite(xyz[i]) || std::abs(xyz[i]) > 1e30)
          L.fail(role + " POSITION holds a non-finite value at vertex " + std::to_string(i / 3));
      TriangleMesh part;
      part.positions.resize(n);
      for (size_t i = 0; i < n; ++i)
        part.positions[i] = glm::vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      auto nrm = p.attributes.find("NORMAL");
      if (nrm != p.attributes.end()) {
        std::vector<double> nn = L.readAccessor(nrm->second, 3, role + " NORMAL");
        if (nn.size() == xyz.size()) {
          part.normals.resize(n);
          for (size_t i = 0; i < n; ++i) {
            glm::dvec3 v(nn[3 * i], nn[3 * i + 1], nn[3 * i + 2]);
            const double len = glm::length(v);
            part.normals[i] =
                (std::isfinite(len) && len > 1e-20) ? glm::vec3(v / len) : glm::vec3(0);
          }
        }
      }
      const std::vector<std::vector<glm::vec3>> targets =
          readMorphTargets(p, n, L, role, posingBudget);
      const std::vector<std::vector<SkinInfluence>> skin = readSkinInfluences(p, n, L, role);
      std::vector<uint32_t> order;
      if (p.indices >= 0) {
        order = L.readIndices(p.indices, n, role + " indices");
      } else {
        order.resize(n);
        for (size_t i = 0; i < n; ++i) order[i] = static_cast<uint32_t>(i);
      }
      if (mode == TINYGLTF_MODE_TRIANGLES) {
        order.resize(order.size() / 3 * 3);
        part.indices = std::move(order);
      } else {
        for (size_t i = 2; i < order.size(); ++i) {
          if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
            if (i % 2 == 0)
              part.indices.insert(part.indices.end(), {order[i - 2], order[i - 1], order[i]});
            else
              part.indices.insert(part.indices.end(), {order[i - 1], order[i - 2], order[i]});
          } else {
            part.indices.insert(part.indices.end(), {order[0], order[i - 1], order[i]});
          }
        }
      }
      // Per vertex of the part as merged, the accessor's vertex it came from.
      std::vector<uint32_t> source(part.positions.size());
      std::iota(source.begin(), source.end(), 0u);
      if (part.normals.empty()) {  // glTF: absent normals are flat
        source = part.indices;
        part = withFlatNormals(part);
      }
      appendPosingData(mesh, source, targets, skin, posingBudget, L);
      mesh.geometry.append(part, glm::dmat4(1.0));
    }
    mesh.weights = gm.weights;
    for (double w : mesh.weights)
      if (!std::isfinite(w)) L.fail("mesh '" + mesh.name + "' has a non-finite morph weight");
    scene.meshes_.push_back(std::move(mesh));
  }

  // Nodes, the tree, names made unique.
  const size_t nodeCount = model.nodes.size();
  scene.nodes_.resize(nodeCount);
  std::map<std::string, int> seen;
  size_t instancesLeft = kMaxInstances;
  for (size_t i = 0; i < nodeCount; ++i) {
    const tinygltf::Node& gn = model.nodes[i];
    Node& node = scene.nodes_[i];
    std::string name = gn.name.empty() ? "node" + std::to_string(i) : gn.name;
    if (seen.count(name)) name += "_" + std::to_string(i);
    seen[name] = static_cast<int>(i);
    node.name = name;
    const std::string label = "node " + std::to_string(i) + " '" + node.name + "'";
    node.local = localTransform(gn, L, label);
    if (gn.mesh >= static_cast<int>(model.meshes.size()))
      L.fail(label + " refers to a missing mesh");
    node.mesh = gn.mesh;
    node.instances = instanceTransforms(gn, L, label, instancesLeft);
    if (gn.camera >= static_cast<int>(model.cameras.size()))
      L.fail(label + " refers to a missing camera");
    node.camera = gn.camera;
    for (int c : gn.children) {
      if (c < 0 || c >= static_cast<int>(nodeCount))
        L.fail(label + " has a missing child " + std::to_string(c));
      if (scene.nodes_[c].parent != -1 || c == static_cast<int>(i))
        L.fail(label + ": node " + std::to_string(c) +
               " has more than one parent (the node graph must be a tree)");
      scene.nodes_[c].parent = static_cast<int>(i);
      node.children.push_back(c);
    }
    if (!gn.extras_json_string.empty()) {
      json extras = json::parse(gn.extras_json_string, nullptr, false);
      const std::string where = label + " extras";
      // A member neither takes (a misspelling, or an exporter's own) is ignored but said, so
      // that a misspelt padding does not quietly become the default.
      const auto onlyMembers = [&](const json& spec, const std::string& what,
                                   std::initializer_list<const char*> known) {
        std::string list;
        for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
        for (const auto& item : spec.items()) {
          const std::string& key = item.key();
          if (std::find_if(known.begin(), known.end(), [&](const char* k) { return key == k; }) ==
              known.end())
            scene.warnings_.push_back(scene.displayName_ + ": " + where + "." + what +
                                      " has no member '" + key + "' (it takes " + list +
                                      "); ignored");
        }
      };
      if (auto f = extrasEntry(extras, "aofield")) {
        if (!f->is_object()) L.fail(where + ".aofield must be an object");
        onlyMembers(*f, "aofield", {"res", "padding"});
        FieldSpec spec;
        spec.res = intVector<3>(*f, "res", where + ".aofield", L);
        spec.padding = number(*f, "padding", where + ".aofield", L);
        node.field = spec;
      }
      if (auto d = extrasEntry(extras, "aodecal")) {
        if (!d->is_object()) L.fail(where + ".aodecal must be an object");
        onlyMembers(*d, "aodecal", {"res", "plane", "height", "padding"});
        DecalSpec spec;
        spec.res = intVector<2>(*d, "res", where + ".aodecal", L);
        spec.height = number(*d, "height", where + ".aodecal", L);
        spec.padding = number(*d, "padding", where + ".aodecal", L);
        if (d->contains("plane")) {
          const json& pl = (*d)["plane"];
          if (pl.is_string()) {
            if (pl.get<std::string>() != "auto")
              L.fail(where + ".aodecal.plane must be \"auto\" or [nx, ny, nz, d]");
          } else if (pl.is_array() && pl.size() == 4) {
            glm::dvec4 v;
            for (int k = 0; k < 4; ++k) {
              if (!pl[k].is_number()) L.fail(where + ".aodecal.plane must hold 4 numbers");
              v[k] = pl[k].get<double>();
            }
            spec.plane = v;
          } else {
            L.fail(where + ".aodecal.plane must be \"auto\" or [nx, ny, nz, d]");
          }
        }
        node.decal = spec;
      }
    }
  }

  const std::vector<glm::dmat4> tree = treeTransforms(scene.nodes_, L);

  // The default scene's roots; world transforms by walking down (no cycles: the tree check
  // above gives every node at most one parent, and a cycle would need a parentless root).
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int si =
        model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size())
            ? model.defaultScene
            : 0;
    roots = model.scenes[si].nodes;
  } else {
    for (size_t i = 0; i < nodeCount; ++i)
      if (scene.nodes_[i].parent < 0) roots.push_back(static_cast<int>(i));
  }
  std::vector<char> visited(nodeCount, 0);
  std::function<void(int, const glm::dmat4&)> walk = [&](int i, const glm::dmat4& parentWorld) {
    if (visited[i])
      L.fail("node " + std::to_string(i) + " is reached twice (a cycle or a shared node)");
    visited[i] = 1;
    Node& node = scene.nodes_[i];
    node.inScene = true;
    node.world = parentWorld * node.local;
    for (int c : node.children) walk(c, node.world);
  };
  for (int r : roots) {
    if (r < 0 || r >= static_cast<int>(nodeCount))
      L.fail("the scene refers to a missing node " + std::to_string(r));
    if (scene.nodes_[r].parent >= 0)
      L.fail("scene root node " + std::to_string(r) + " has a parent");
    walk(r, glm::dmat4(1.0));
  }
  // A mesh can be drawn by many nodes and many instances: a small file can ask for more
  // triangles and vertices than any machine holds. Every node counts, in the default scene or
  // not (--object may name any).
  size_t triangles = 0, vertices = 0;
  for (const Node& node : scene.nodes_) {
    if (node.mesh < 0) continue;
    const size_t copies = node.instances ? node.instances->size() : 1;  // <= kMaxInstances
    const TriangleMesh& g = scene.meshes_[node.mesh].geometry;
    triangles += std::min(copies * g.triangleCount(), kMaxTriangles + 1);
    vertices += std::min(copies * g.positions.size(), kMaxTriangles + 1);
    if (triangles > kMaxTriangles || vertices > kMaxTriangles)
      L.fail("the scene draws more than " + std::to_string(kMaxTriangles) +
             " triangles or vertices (its meshes with every node and instance that draws them)");
  }

  // Skins, then every node that poses its mesh gets a posed copy of its own (counted above
  // like the mesh it copies).
  std::vector<std::vector<glm::dmat4>> jointTransforms(model.skins.size());
  for (size_t si = 0; si < model.skins.size(); ++si) {
    const tinygltf::Skin& skin = model.skins[si];
    const std::string label = "skin " + std::to_string(si);
    std::vector<double> ibm;
    if (skin.inverseBindMatrices >= 0) {
      if (L.accessorCount(skin.inverseBindMatrices, label + " inverseBindMatrices") <
          skin.joints.size())
        L.fail(label + " has fewer inverseBindMatrices than joints");
      ibm = L.readAccessor(skin.inverseBindMatrices, 16, label + " inverseBindMatrices");
    }
    for (size_t j = 0; j < skin.joints.size(); ++j) {
      const int joint = skin.joints[j];
      if (joint < 0 || joint >= static_cast<int>(nodeCount))
        L.fail(label + " has a missing joint node " + std::to_string(joint));
      glm::dmat4 inverseBind(1.0);
      if (!ibm.empty())
        for (int k = 0; k < 16; ++k) {
          if (!std::isfinite(ibm[16 * j + k]) || std::abs(ibm[16 * j + k]) > 1e30)
            L.fail(label + " inverse bind matrix " + std::to_string(j) +
                   " holds a non-finite or implausibly large value");
          inverseBind[k / 4][k % 4] = ibm[16 * j + k];  // column-major, as glTF stores it
        }
      jointTransforms[si].push_back(tree[joint] * inverseBind);
    }
  }
  for (size_t i = 0; i < nodeCount; ++i) {
    const tinygltf::Node& gn = model.nodes[i];
    Node& node = scene.nodes_[i];
    if (node.mesh < 0) continue;
    const std::string label = "node " + std::to_string(i) + " '" + node.name + "'";
    if (gn.skin >= static_cast<int>(model.skins.size()))
      L.fail(label + " refers to a missing skin");
    for (double w : gn.weights)
      if (!std::isfinite(w)) L.fail(label + " has a non-finite morph weight");
    const std::vector<glm::dmat4>* joints = gn.skin >= 0 ? &jointTransforms[gn.skin] : nullptr;
    std::optional<TriangleMesh> posed = posedMesh(
        scene.meshes_[node.mesh], gn, tree, static_cast<int>(i), joints, posingBudget, L, label);
    if (!posed) continue;
    scene.meshes_.push_back({scene.meshes_[node.mesh].name, std::move(*posed), {}, {}, {}, {}});
    node.mesh = static_cast<int>(scene.meshes_.size() - 1);
  }

  // Cameras: perspective ones, named after the first scene node that uses them.
  for (size_t ci = 0; ci < model.cameras.size(); ++ci) {
    const tinygltf::Camera& gc = model.cameras[ci];
    CameraDef cam;
    if (gc.type == "perspective") {
      cam.yfov = gc.perspective.yfov;
      if (gc.perspective.aspectRatio > 0) cam.aspect = gc.perspective.aspectRatio;
      cam.znear = gc.perspective.znear;
      if (gc.perspective.zfar > 0) cam.zfar = gc.perspective.zfar;
      if (!(cam.yfov > 0 && cam.yfov < 3.14159))
        L.fail("camera " + std::to_string(ci) + " has an invalid yfov");
    }
    for (size_t i = 0; i < nodeCount; ++i) {
      if (scene.nodes_[i].camera == static_cast<int>(ci) && scene.nodes_[i].inScene) {
        cam.node = static_cast<int>(i);
        cam.name = scene.nodes_[i].name;
        break;
      }
    }
    if (cam.name.empty()) cam.name = gc.name.empty() ? "camera" + std::to_string(ci) : gc.name;
    scene.cameras_.push_back(cam);
  }
  return scene;
}

int Scene::findNode(const std::string& name) const {
  for (size_t i = 0; i < nodes_.size(); ++i)
    if (nodes_[i].name == name) return static_cast<int>(i);
  return -1;
}

void Scene::appendNodeMesh(TriangleMesh& out, int node, const glm::dmat4& transform) const {
  const Node& n = nodes_[node];
  if (n.mesh < 0) return;
  if (!n.instances) {
    out.append(meshes_[n.mesh].geometry, transform);
    return;
  }
  for (const glm::dmat4& instance : *n.instances)
    out.append(meshes_[n.mesh].geometry, transform * instance);
}

bool isFinite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

bool isInvertible(const glm::dmat4& m) {
  const glm::dmat3 a(m);
  const double scale = glm::length(a[0]) * glm::length(a[1]) * glm::length(a[2]);
  return scale > 0.0 && std::abs(glm::determinant(a)) > 1e-9 * scale;
}

TriangleMesh Scene::objectGeometry(int root) const {
  TriangleMesh out;
  std::function<void(int, const glm::dmat4&)> walk = [&](int i, const glm::dmat4& toRoot) {
    appendNodeMesh(out, i, toRoot);
    for (int c : nodes_[i].children)
      if (!nodes_[c].isObject()) walk(c, toRoot * nodes_[c].local);
  };
  walk(root, glm::dmat4(1.0));
  return out;
}

TriangleMesh Scene::worldGeometry(std::vector<int>* nodeOfTriangle) const {
  TriangleMesh out;
  if (nodeOfTriangle) nodeOfTriangle->clear();
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    if (!n.inScene || n.mesh < 0) continue;
    appendNodeMesh(out, static_cast<int>(i), n.world);
    if (nodeOfTriangle) nodeOfTriangle->resize(out.triangleCount(), static_cast<int>(i));
  }
  return out;
}

bool Scene::isInSubtree(int node, int ancestor) const {
  for (int i = node; i >= 0; i = nodes_[i].parent)
    if (i == ancestor) return true;
  return false;
}

bool Scene::isInObject(int node, int object) const {
  for (int i = node; i >= 0; i = nodes_[i].parent) {
    if (i == object) return true;
    if (nodes_[i].isObject()) return false;
  }
  return false;
}

// worldGeometry().bounds() without building the world mesh: each referenced vertex as
// worldGeometry places it (rounded to float), so the box is the same.
Box Scene::worldBounds() const {
  Box b;
  for (const Node& n : nodes_) {
    if (!n.inScene || n.mesh < 0) continue;
    const TriangleMesh& mesh = meshes_[n.mesh].geometry;
    const glm::dmat4 once(1.0);
    const std::span<const glm::dmat4> copies =
        n.instances ? std::span<const glm::dmat4>(*n.instances) : std::span(&once, 1);
    for (const glm::dmat4& instance : copies) {
      const glm::dmat4 m = n.world * instance;
      for (uint32_t i : mesh.indices)
        b.extend(glm::dvec3(glm::vec3(m * glm::dvec4(mesh.positions[i], 1.0))));
    }
  }
  return b;
}

}  // namespace aof
