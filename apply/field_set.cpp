#include "apply/field_set.h"

#include "base/error.h"
#include "base/hash.h"
#include "base/manifest.h"

namespace aof::apply {

namespace {

// The scene node an entry belongs to, checked against the geometry it was baked from.
int placedNode(const Scene& scene, const ManifestEntry& e, const std::filesystem::path& dir) {
  const int node = scene.findNode(e.node);
  const std::string mismatch = dir.string() + " does not match " + scene.displayName() + ": ";
  if (node < 0) throw Error(mismatch + "the scene has no node '" + e.node + "'");
  if (!scene.nodes()[node].inScene)
    throw Error(mismatch + "node '" + e.node + "' is not in the default scene");
  if (!isInvertible(scene.nodes()[node].world))
    throw Error(scene.displayName() + ": node '" + e.node +
                "' has a singular world transform (a zero scale, or axes that coincide): its " +
                e.kind + " cannot be placed");
  if (!e.geometryHash.empty() && geometryHash(scene.objectGeometry(node)) != e.geometryHash)
    throw Error(mismatch + "node '" + e.node + "' has other geometry than its " + e.kind +
                " was baked from (rebake)");
  return node;
}

std::vector<uint8_t> selfMask(const Scene& scene, int node) {
  std::vector<uint8_t> mask(scene.nodes().size(), 0);
  for (size_t i = 0; i < scene.nodes().size(); ++i)
    if (scene.isInObject(static_cast<int>(i), node)) mask[i] = 1;
  return mask;
}

const std::string& fileOf(const ManifestEntry& e, FieldFormat format,
                          const std::filesystem::path& manifestPath) {
  auto file = e.files.find(format == FieldFormat::Rgba8 ? "runtime" : "exr");
  if (file == e.files.end())
    throw Error(manifestPath.string() + ": entry '" + e.node + "' lists no " + e.kind + " file");
  return file->second;
}

FieldInstance loadField(const Scene& scene, const ManifestEntry& e, int node,
                        const std::filesystem::path& dir, FieldFormat format,
                        const std::filesystem::path& manifestPath) {
  FieldInstance f;
  f.node = e.node;
  f.nodeIndex = node;
  f.worldFromObject = scene.nodes()[node].world;
  f.objectFromWorld = glm::inverse(f.worldFromObject);
  f.format = format;
  const std::string& file = fileOf(e, format, manifestPath);
  if (format == FieldFormat::Rgba8) {
    f.rgba8 = readRuntimeField(dir / file);
    f.res = f.rgba8.header.res;
    f.box = {glm::dvec3(f.rgba8.header.boxMin), glm::dvec3(f.rgba8.header.boxMax)};
    f.bytes = f.rgba8.texels.size();
  } else {
    FieldVolume v = readFieldExr(dir / file);
    f.res = v.res;
    f.box = v.box;
    f.voxels = std::move(v.voxels);
    f.bytes = f.voxels.size() * sizeof(glm::vec4);
  }
  f.isSelf = selfMask(scene, node);
  return f;
}

DecalInstance loadDecal(const Scene& scene, const ManifestEntry& e, int node,
                        const std::filesystem::path& dir, FieldFormat format,
                        const std::filesystem::path& manifestPath) {
  DecalInstance d;
  d.node = e.node;
  d.nodeIndex = node;
  d.format = format;
  const std::string& file = fileOf(e, format, manifestPath);
  DecalFrame frame;
  if (format == FieldFormat::Rgba8) {
    d.dxt5 = readRuntimeDecal(dir / file);
    d.res = d.dxt5.header.res;
    frame = d.dxt5.header.frame();
    d.texels = decodeDecalTexels(d.dxt5);
    d.bytes = d.dxt5.blocks.size();
  } else {
    DecalImage img = readDecalExr(dir / file);
    d.res = img.res;
    frame = img.frame;
    d.layers = std::move(img.layers);
    d.bytes = d.layers.size() * sizeof(glm::vec4);
  }
  d.worldFromDecal = scene.nodes()[node].world * frame.objectFromDecal();
  d.decalFromWorld = glm::inverse(d.worldFromDecal);
  const glm::dmat3 m(d.worldFromDecal);
  const glm::dvec3 n = glm::cross(m[0], m[1]);
  d.planeNormal = glm::normalize(glm::dot(n, m[2]) < 0.0 ? -n : n);
  d.isSelf = selfMask(scene, node);
  return d;
}

}  // namespace

Box DecalInstance::worldBounds() const {
  return Box{{0.0, 0.0, -kDecalBelow}, {1.0, 1.0, 1.0}}.transformed(worldFromDecal);
}

FieldSet loadFieldSet(const Scene& scene, const std::filesystem::path& dir, FieldFormat format) {
  const std::filesystem::path manifestPath = dir / "manifest.json";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw Error(dir.string() + ": fields directory does not exist");
  if (!std::filesystem::exists(manifestPath, ec))
    throw Error(dir.string() +
                ": not a fields directory (no manifest.json; run aofield bake first)");
  const Manifest manifest = Manifest::read(manifestPath);
  FieldSet set;
  for (const ManifestEntry& e : manifest.entries) {
    if (e.kind == "field")
      set.fields.push_back(
          loadField(scene, e, placedNode(scene, e, dir), dir, format, manifestPath));
    else if (e.kind == "decal")
      set.decals.push_back(
          loadDecal(scene, e, placedNode(scene, e, dir), dir, format, manifestPath));
  }
  return set;
}

}  // namespace aof::apply
