// `aofield bake`: choose the scene's objects, resolve their settings, bake every field, and
// write the files and manifest.json only once everything has succeeded.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bake_gl/decal_baker.h"
#include "bake_gl/decal_plan.h"
#include "bake_gl/field_baker.h"
#include "base/field.h"
#include "base/manifest.h"
#include "base/scene.h"
#include "gl/context.h"

namespace aof::bake {

inline constexpr int kMinCube = 4;
inline constexpr int kMaxCube = 1024;
inline constexpr double kMaxLodErrorTexels = 8.0;  // --lod-error's range is 0 to this
inline constexpr int kDefaultCube = 32;
// The revision of the field bake's algorithms, part of bakeKey: bumped by every change that
// changes a field's bytes for the same geometry and settings, so that a cache keyed by
// bakeKey never serves another revision's bytes.  2: voxels proven inside closed geometry are
// not rendered (winding.h), --refine renders voxels near the surface.
inline constexpr int kFieldBakeRevision = 2;
inline constexpr int kDefaultLongestRes = 16;

struct BakeOptions {
  std::filesystem::path outDir = "out";
  // --object; empty = the nodes with extras.aofield or extras.aodecal
  std::vector<std::string> objects;
  std::optional<glm::ivec3> res;  // overrides extras
  std::optional<int> cube;
  std::optional<double> padding;
  double resScale = 1.0;  // multiplies every object's resolution (report sweeps)
  gl::Backend backend = gl::Backend::Auto;
  int threads = 1;
  Method method = Method::Raster;
  double lodErrorTexels = 0.5;   // raster: simplified meshes where their error stays under this
  double refineTolerance = 0.0;  // --refine: FieldBakeRequest::refineTolerance (0 = off)
  Boundary boundary = Boundary::Fade;
  bool progressBar = false;
  // Decals (nodes with extras.aodecal).
  std::optional<glm::ivec2> decalRes;  // overrides extras
  DecalMethod decalMethod = DecalMethod::HeightField;
  bool decalFillInterior = true;
  int decalAzimuths = 64;
  int decalRays = 256;
  // Bake the extras.aodecal nodes as fields (the report's same-memory comparison).
  bool decalsAsFields = false;
};

struct ObjectPlan {
  int node = -1;
  std::string name;  // node name
  std::string stem;  // file name stem: NAME.aofield, NAME.aofield.exr
  TriangleMesh geometry;
  glm::ivec3 res{0};
  double padding = 0.0;
  Box box;
  int cube = kDefaultCube;
  std::string geometryHash;  // object-space geometry
};

// The fields to bake: the selected nodes that are not decals.  Throws aof::Error (naming
// the scene file and node) for anything that cannot be baked.
std::vector<ObjectPlan> planBake(const Scene& scene, const BakeOptions& options);
// The decals to bake: the selected nodes with extras.aodecal.
std::vector<DecalPlan> planDecals(const Scene& scene, const BakeOptions& options);

// The key that determines a bake's output: geometry, settings and format version.
std::string bakeKey(const ObjectPlan& plan, const BakeOptions& options);
// What bakeField needs for the plan under these options: every bake of a plan, local or on the
// server, asks for it here, so that the same key gives the same bytes.
FieldBakeRequest fieldRequest(const ObjectPlan& plan, const BakeOptions& options);

struct BakedObject {
  ObjectPlan plan;
  FieldBakeResult result;
};

// Writes NAME.aofield.exr and NAME.aofield into `dir`; returns the manifest entry.
ManifestEntry writeBakedObject(const Scene& scene, const BakedObject& baked,
                               const BakeOptions& options, const std::filesystem::path& dir);

std::string decalBakeKey(const DecalPlan& plan, const BakeOptions& options);
// Writes NAME.aodecal.exr and NAME.aodecal into `dir`; returns the manifest entry.
ManifestEntry writeBakedDecal(const Scene& scene, const DecalPlan& plan,
                              const DecalBakeResult& baked, const BakeOptions& options,
                              const std::filesystem::path& dir);
DecalBakeRequest decalRequest(const DecalPlan& plan, const BakeOptions& options);
// Bakes every decal on the pool's first worker (nothing is written).
std::vector<DecalBakeResult> bakeDecals(GlWorkerPool& pool, const std::vector<DecalPlan>& plans,
                                        const BakeOptions& options);

struct BakeSummary {
  std::vector<ManifestEntry> entries;
  size_t voxels = 0;
  size_t decalTexels = 0;
  double seconds = 0.0;
  std::string glDescription;
  std::vector<std::string> warnings;  // baked, but perhaps not as the user meant
  nlohmann::json toJson() const;
};

// The whole command; nothing is written unless every object bakes, and then every file
// appears together, the manifest (its settings with `extraSettings` merged in) last.
BakeSummary bakeScene(const Scene& scene, const BakeOptions& options,
                      const nlohmann::json& extraSettings = nlohmann::json::object());

nlohmann::json bakeSettingsJson(const BakeOptions& options);

// What the user should hear about a baked decal: its plan's guesses, and a texture that came
// out empty.
std::vector<std::string> decalWarnings(const DecalPlan& plan, const DecalBakeResult& baked);

}  // namespace aof::bake
