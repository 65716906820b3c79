#include "apply/field_set.h"

#include "base/error.h"
#include "base/hash.h"
#include "base/manifest.h"

namespace aof::apply {

FieldSet loadFieldSet(const Scene& scene, const std::filesystem::path& dir, FieldFormat format) {
  const std::filesystem::path manifestPath = dir / "manifest.json";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw Error(dir.string() + ": fields directory does not exist");
  if (!std::filesystem::exists(manifestPath, ec))
    throw Error(dir.string() + ": not a fields directory (no manifest.json; run aofield bake first)");
  const Manifest manifest = Manifest::read(manifestPath);
  FieldSet set;
  for (const ManifestEntry& e : manifest.entries) {
    if (e.kind != "field") continue;
    const int node = scene.findNode(e.node);
    const std::string mismatch = dir.string() + " does not match " + scene.displayName() + ": ";
    if (node < 0) throw Error(mismatch + "the scene has no node '" + e.node + "'");
    if (!scene.nodes()[node].inScene) throw Error(mismatch + "node '" + e.node + "' is not in the default scene");
    const TriangleMesh geometry = scene.subtreeGeometry(node);
    Sha256 h;
    h.update(std::as_bytes(std::span(geometry.positions)));
    h.update(std::as_bytes(std::span(geometry.indices)));
    if (!e.geometryHash.empty() && h.hex() != e.geometryHash)
      throw Error(mismatch + "node '" + e.node + "' has other geometry than the field was baked from (rebake)");
    FieldInstance f;
    f.node = e.node;
    f.nodeIndex = node;
    f.worldFromObject = scene.nodes()[node].world;
    f.objectFromWorld = glm::inverse(f.worldFromObject);
    f.format = format;
    auto file = e.files.find(format == FieldFormat::Rgba8 ? "runtime" : "exr");
    if (file == e.files.end()) throw Error(manifestPath.string() + ": entry '" + e.node + "' lists no field file");
    if (format == FieldFormat::Rgba8) {
      f.rgba8 = readRuntimeField(dir / file->second);
      f.res = f.rgba8.header.res;
      f.box = {glm::dvec3(f.rgba8.header.boxMin), glm::dvec3(f.rgba8.header.boxMax)};
      f.bytes = f.rgba8.texels.size();
    } else {
      FieldVolume v = readFieldExr(dir / file->second);
      f.res = v.res;
      f.box = v.box;
      f.voxels = std::move(v.voxels);
      f.bytes = f.voxels.size() * sizeof(glm::vec4);
    }
    f.isSelf.assign(scene.nodes().size(), 0);
    for (size_t i = 0; i < scene.nodes().size(); ++i)
      if (scene.isInSubtree(static_cast<int>(i), node)) f.isSelf[i] = 1;
    set.fields.push_back(std::move(f));
  }
  return set;
}

}  // namespace aof::apply
