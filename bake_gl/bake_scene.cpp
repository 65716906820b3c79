#include "bake_gl/bake_scene.h"

#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "bake_gl/decal_occlusion.h"
#include "bake_gl/progress.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "base/hash.h"

namespace aof::bake {
namespace {

std::string fileStem(const std::string& name) {
  std::string s;
  for (char c : name)
    s +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  if (s.empty() || s[0] == '.') s = "_" + s;
  return s;
}

glm::ivec3 defaultRes(const glm::dvec3& size) {
  const double longest = std::max({size.x, size.y, size.z});
  glm::ivec3 r;
  for (int c = 0; c < 3; ++c)
    r[c] = std::clamp(static_cast<int>(std::lround(kDefaultLongestRes * size[c] / longest)), 4,
                      kDefaultLongestRes);
  return r;
}

void checkRes(const glm::ivec3& res, const std::string& where) {
  static const char* axes = "xyz";
  for (int c = 0; c < 3; ++c)
    if (res[c] < 1 || res[c] > kMaxFieldRes)
      throw Error(where + ": res " + std::to_string(res[c]) + " on the " + axes[c] +
                  " axis is out of range 1.." + std::to_string(kMaxFieldRes));
}

}  // namespace

namespace {

// --object's nodes, or every node of the default scene that asks for a field or decal.
std::vector<int> selectedNodes(const Scene& scene, const BakeOptions& options) {
  std::vector<int> selected;
  if (!options.objects.empty()) {
    for (const std::string& name : options.objects) {
      const int n = scene.findNode(name);
      if (n < 0) throw Error(scene.displayName() + ": no node named '" + name + "'");
      if (std::find(selected.begin(), selected.end(), n) == selected.end()) selected.push_back(n);
    }
  } else {
    for (size_t i = 0; i < scene.nodes().size(); ++i)
      if ((scene.nodes()[i].field || scene.nodes()[i].decal) && scene.nodes()[i].inScene)
        selected.push_back(static_cast<int>(i));
  }
  for (int n : selected)
    if (scene.nodes()[n].field && scene.nodes()[n].decal)
      throw Error(scene.displayName() + ": node '" + scene.nodes()[n].name +
                  "' carries both extras.aofield and extras.aodecal; give it one of them");
  return selected;
}

bool bakesAsField(const Node& node, const BakeOptions& options) {
  return !node.decal || options.decalsAsFields;
}

// The file stem of every selected node, fields first, then decals (their files share one
// directory). A name that an earlier node's took gets `_<node index>` appended, again until it
// is neither taken nor any selected node's own name, so no suffix can take another node's name.
std::map<int, std::string> fileStems(const Scene& scene, const BakeOptions& options) {
  std::vector<int> selected = selectedNodes(scene, options);
  std::sort(selected.begin(), selected.end());  // node order, whatever order --object gave
  std::vector<int> order;
  for (bool fields : {true, false})
    for (int n : selected)
      if (bakesAsField(scene.nodes()[n], options) == fields) order.push_back(n);
  std::set<std::string> own, taken;
  for (int n : order) own.insert(fileStem(scene.nodes()[n].name));
  std::map<int, std::string> stems;
  for (int n : order) {
    std::string stem = fileStem(scene.nodes()[n].name);
    if (taken.count(stem)) {
      std::string suffix = "_";
      suffix += std::to_string(n);
      do {
        stem += suffix;
      } while (taken.count(stem) || own.count(stem));
    }
    taken.insert(stem);
    stems[n] = stem;
  }
  return stems;
}

}  // namespace

std::vector<ObjectPlan> planBake(const Scene& scene, const BakeOptions& options) {
  const std::string file = scene.displayName();
  std::vector<int> selected;
  for (int n : selectedNodes(scene, options))
    if (bakesAsField(scene.nodes()[n], options)) selected.push_back(n);
  if (options.res) checkRes(*options.res, "--res");
  if (options.cube && (*options.cube < kMinCube || *options.cube > kMaxCube))
    throw Error("--cube " + std::to_string(*options.cube) + " is out of range " +
                std::to_string(kMinCube) + ".." + std::to_string(kMaxCube));
  if (options.padding && !(*options.padding >= 0.0))
    throw Error("--padding must be a non-negative number");

  std::vector<ObjectPlan> plans;
  const std::map<int, std::string> stems = fileStems(scene, options);
  for (int n : selected) {
    const Node& node = scene.nodes()[n];
    const std::string where = file + ": node '" + node.name + "'";
    ObjectPlan p;
    p.node = n;
    p.name = node.name;
    p.geometry = scene.objectGeometry(n);
    if (p.geometry.empty()) throw Error(where + " has no triangle geometry to bake");
    if (!isInvertible(node.world))
      throw Error(where +
                  ": its world transform is singular (a zero scale, or axes that coincide)");
    const Box bounds = p.geometry.bounds();
    const double extent = std::max({bounds.size().x, bounds.size().y, bounds.size().z});
    if (!(extent > 0.0) || !std::isfinite(extent))
      throw Error(where + ": its geometry has no extent");
    const FieldSpec spec = node.field.value_or(FieldSpec{});
    p.padding = options.padding ? *options.padding : spec.padding.value_or(0.25 * extent);
    if (!(p.padding >= 0.0) || !std::isfinite(p.padding))
      throw Error(where + ": padding must be a non-negative number");
    p.box = bounds.expanded(p.padding);
    p.res = options.res ? *options.res : spec.res.value_or(defaultRes(p.box.size()));
    checkRes(p.res, where);
    if (options.resScale != 1.0)
      for (int c = 0; c < 3; ++c)
        p.res[c] =
            std::clamp(static_cast<int>(std::lround(p.res[c] * options.resScale)), 1, kMaxFieldRes);
    p.cube = options.cube.value_or(kDefaultCube);
    p.stem = stems.at(n);
    p.geometryHash = geometryHash(p.geometry);
    plans.push_back(std::move(p));
  }
  return plans;
}

std::vector<DecalPlan> planDecals(const Scene& scene, const BakeOptions& options) {
  if (options.decalRes)
    for (int c = 0; c < 2; ++c)
      if ((*options.decalRes)[c] < kMinDecalRes || (*options.decalRes)[c] > kMaxDecalRes)
        throw Error("--decal-res " + std::to_string((*options.decalRes)[c]) + " is out of range " +
                    std::to_string(kMinDecalRes) + ".." + std::to_string(kMaxDecalRes));
  const std::map<int, std::string> stems = fileStems(scene, options);
  std::vector<DecalPlan> plans;
  for (int n : selectedNodes(scene, options)) {
    if (bakesAsField(scene.nodes()[n], options)) continue;
    DecalPlan p = planDecal(scene, n, {.res = options.decalRes, .resScale = options.resScale});
    p.stem = stems.at(n);
    plans.push_back(std::move(p));
  }
  return plans;
}

FieldBakeRequest fieldRequest(const ObjectPlan& plan, const BakeOptions& options) {
  FieldBakeRequest req;
  req.object = &plan.geometry;
  req.res = plan.res;
  req.box = plan.box;
  req.cube = plan.cube;
  req.boundary = options.boundary;
  req.method = options.method;
  req.lodErrorTexels = options.lodErrorTexels;
  req.refineTolerance = options.refineTolerance;
  return req;
}

DecalBakeRequest decalRequest(const DecalPlan& plan, const BakeOptions& o) {
  DecalBakeRequest r;
  r.plan = &plan;
  r.method = o.decalMethod;
  r.boundary = o.boundary;
  r.fillInterior = o.decalFillInterior;
  r.azimuths = o.decalAzimuths;
  r.rays = o.decalRays;
  r.threads = std::max(1, o.threads);
  return r;
}

namespace {

nlohmann::json vec3Json(const glm::dvec3& v) {
  return {v.x, v.y, v.z};
}

nlohmann::json decalSettingsJson(const DecalPlan& p, const DecalBakeRequest& r) {
  return {{"res", {p.res.x, p.res.y}},
          {"height", p.height},
          {"padding", p.margin},
          {"plane", {p.plane.x, p.plane.y, p.plane.z, p.plane.w}},
          {"plane_source", p.autoPlane ? "auto" : "explicit"},
          {"origin", vec3Json(p.objectFrame.origin)},
          {"u", vec3Json(p.objectFrame.u)},
          {"v", vec3Json(p.objectFrame.v)},
          {"n", vec3Json(p.objectFrame.n)},
          {"method", toString(r.method)},
          {"boundary", toString(r.boundary)},
          {"fill_interior", r.fillInterior},
          {"azimuths", r.method == DecalMethod::HeightField ? r.azimuths : 0},
          {"rays", r.method == DecalMethod::Raycast ? stratifiedRayCount(r.rays) : 0},
          {"oversample", r.oversample}};
}

}  // namespace

std::string decalBakeKey(const DecalPlan& p, const BakeOptions& o) {
  Sha256 h;
  h.update("aofield-decal-key v" + std::to_string(kDecalFormatVersion) + "\n");
  h.update(p.geometryHash);
  h.update(decalSettingsJson(p, decalRequest(p, o)).dump());
  return h.hex();
}

ManifestEntry writeBakedDecal(const Scene& scene, const DecalPlan& p, const DecalBakeResult& b,
                              const BakeOptions& o, const std::filesystem::path& dir) {
  ManifestEntry e;
  e.kind = "decal";
  e.node = p.name;
  e.nodeIndex = p.node;
  e.world = scene.nodes()[p.node].world;
  const std::string exrName = p.stem + ".aodecal.exr", runtimeName = p.stem + ".aodecal";
  writeDecalExr(b.image, dir / exrName);
  writeRuntimeDecal(toRuntime(b.image), dir / runtimeName);
  e.files = {{"exr", exrName}, {"runtime", runtimeName}};
  e.sha256 = {{exrName, sha256File(dir / exrName)}, {runtimeName, sha256File(dir / runtimeName)}};
  e.settings = decalSettingsJson(p, decalRequest(p, o));
  e.settings["edge_max"] = b.image.edgeMax;
  e.settings["interior_texels"] = b.interiorTexels;
  e.settings["heightfield_res"] = {b.heightFieldRes.x, b.heightFieldRes.y};
  e.settings["runtime_bytes"] = toRuntime(b.image).blocks.size();
  e.settings["bake_key"] = decalBakeKey(p, o);
  e.geometryHash = p.geometryHash;
  e.triangles = p.objectGeometry.triangleCount();
  e.bakeSeconds = b.seconds;
  return e;
}

std::vector<DecalBakeResult> bakeDecals(GlWorkerPool& pool, const std::vector<DecalPlan>& plans,
                                        const BakeOptions& options) {
  std::vector<DecalBakeResult> out;
  if (plans.empty()) return out;
  // The height-field render is one small draw; the integration runs on options.threads CPU threads.
  pool.run([&](gl::Context& ctx, int worker) {
    if (worker == 0)
      for (const DecalPlan& d : plans) out.push_back(bakeDecal(ctx, decalRequest(d, options)));
  });
  return out;
}

nlohmann::json bakeSettingsJson(const BakeOptions& o) {
  nlohmann::json j = {{"method", toString(o.method)},
                      {"boundary", toString(o.boundary)},
                      {"gl", gl::toString(o.backend)},
                      {"lod_error_texels", o.lodErrorTexels}};
  if (o.refineTolerance > 0.0) j["refine_tolerance"] = o.refineTolerance;  // absent when off
  return j;
}

std::string bakeKey(const ObjectPlan& p, const BakeOptions& o) {
  Sha256 h;
  h.update("aofield-bake-key v" + std::to_string(kFieldFormatVersion) +
           (kFieldBakeRevision > 1 ? " r" + std::to_string(kFieldBakeRevision) : "") + "\n");
  h.update(p.geometryHash);
  const nlohmann::json settings = {
      {"res", {p.res.x, p.res.y, p.res.z}},
      {"box_min", {p.box.min.x, p.box.min.y, p.box.min.z}},
      {"box_max", {p.box.max.x, p.box.max.y, p.box.max.z}},
      {"cube", p.cube},
      {"method", toString(o.method)},
      {"lod_error_texels", o.method == Method::Raster ? o.lodErrorTexels : 0.0},
      {"boundary", toString(o.boundary)}};
  h.update(settings.dump());
  // Only when on, so that the keys of bakes without refinement stay what they were.
  if (o.refineTolerance > 0.0)
    h.update(nlohmann::json{{"refine_tolerance", o.refineTolerance}}.dump());
  return h.hex();
}

ManifestEntry writeBakedObject(const Scene& scene, const BakedObject& b, const BakeOptions& o,
                               const std::filesystem::path& dir) {
  const ObjectPlan& p = b.plan;
  ManifestEntry e;
  e.kind = "field";
  e.node = p.name;
  e.nodeIndex = p.node;
  e.world = scene.nodes()[p.node].world;
  const std::string exrName = p.stem + ".aofield.exr", runtimeName = p.stem + ".aofield";
  writeFieldExr(b.result.field, dir / exrName);
  writeRuntimeField(toRuntime(b.result.field), dir / runtimeName);
  e.files = {{"exr", exrName}, {"runtime", runtimeName}};
  e.sha256 = {{exrName, sha256File(dir / exrName)}, {runtimeName, sha256File(dir / runtimeName)}};
  e.settings = {{"res", {p.res.x, p.res.y, p.res.z}},
                {"padding", p.padding},
                {"box_min", {p.box.min.x, p.box.min.y, p.box.min.z}},
                {"box_max", {p.box.max.x, p.box.max.y, p.box.max.z}},
                {"cube", p.cube},
                {"boundary", toString(o.boundary)},
                {"method", toString(o.method)},
                {"shell_max_a", b.result.field.shellMaxA},
                {"interior_voxels", b.result.interiorVoxels},
                {"bake_key", bakeKey(p, o)}};
  e.geometryHash = p.geometryHash;
  e.triangles = p.geometry.triangleCount();
  e.bakeSeconds = b.result.seconds;
  return e;
}

std::vector<std::string> decalWarnings(const DecalPlan& plan, const DecalBakeResult& baked) {
  std::vector<std::string> warnings = plan.warnings;
  float most = 0.0f;
  for (const glm::vec4& t : baked.image.layers) most = std::max({most, t.x, t.y, t.z, t.w});
  if (!(most >= 0.5f / 255.0f))
    warnings.push_back("node '" + plan.name +
                       "' (aodecal): the decal is empty (no texel darker than 1/510): at its "
                       "resolution nothing of the object occludes the plane (check its height, "
                       "res and padding against the object's size)");
  return warnings;
}

nlohmann::json BakeSummary::toJson() const {
  nlohmann::json objects = nlohmann::json::array();
  for (const ManifestEntry& e : entries)
    objects.push_back({{"node", e.node},
                       {"files", e.files},
                       {"triangles", e.triangles},
                       {"bake_seconds", e.bakeSeconds}});
  return {{"objects", objects},
          {"voxels", voxels},
          {"decal_texels", decalTexels},
          {"seconds", seconds},
          {"voxels_per_second", seconds > 0 ? voxels / seconds : 0.0},
          {"gl", glDescription},
          {"warnings", warnings}};
}

BakeSummary bakeScene(const Scene& scene, const BakeOptions& options,
                      const nlohmann::json& extraSettings) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<ObjectPlan> plans = planBake(scene, options);
  const std::vector<DecalPlan> decals = planDecals(scene, options);
  BakeSummary summary;
  if (plans.empty() && decals.empty()) return summary;
  size_t totalVoxels = 0;
  for (const ObjectPlan& p : plans) totalVoxels += static_cast<size_t>(p.res.x) * p.res.y * p.res.z;
  StagedDirectory out(options.outDir);  // an output directory it cannot make fails here

  GlWorkerPool pool(options.backend, options.threads);
  summary.glDescription = pool.description();
  std::vector<BakedObject> baked;
  {
    ProgressBar bar(totalVoxels, options.progressBar);
    for (ObjectPlan& p : plans) {
      FieldBakeResult r = bakeField(pool, fieldRequest(p, options), [&](size_t n) { bar.add(n); });
      baked.push_back({std::move(p), std::move(r)});
    }
  }
  const std::vector<DecalBakeResult> bakedDecals = bakeDecals(pool, decals, options);

  Manifest manifest;
  manifest.toolVersion = toolVersion();
  manifest.inputFile = scene.displayName();
  manifest.inputHash = scene.contentHash();
  manifest.settings = bakeSettingsJson(options);
  manifest.settings["gl_context"] = summary.glDescription;
  manifest.settings.update(extraSettings);
  out.fill([&] {
    for (const BakedObject& b : baked) {
      manifest.entries.push_back(writeBakedObject(scene, b, options, out.staging()));
      summary.voxels += b.result.field.voxelCount();
    }
    for (size_t i = 0; i < decals.size(); ++i) {
      manifest.entries.push_back(
          writeBakedDecal(scene, decals[i], bakedDecals[i], options, out.staging()));
      summary.decalTexels += static_cast<size_t>(decals[i].res.x) * decals[i].res.y;
      for (std::string& w : decalWarnings(decals[i], bakedDecals[i]))
        summary.warnings.push_back(std::move(w));
    }
    manifest.write(out.staging() / "manifest.json");
  });
  out.commit("manifest.json");
  summary.entries = manifest.entries;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace aof::bake
