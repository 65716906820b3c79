#include "report/report.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "apply/field_set.h"
#include "bake_gl/bake_scene.h"
#include "base/atomic_file.h"
#include "base/camera.h"
#include "base/error.h"
#include "gbuffer/gbuffer_renderer.h"
#include "measure/compare.h"
#include "measure/truth.h"
#include "report/decal_study.h"
#include "report/heatmap.h"

namespace aof::report {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct BakeConfig {
  double resScale;
  int cube;
  Boundary boundary;
  // The bake method and its shortcuts (issue 8: each shown against its error and time).
  bake::Method method = bake::Method::Raster;
  double lodErrorTexels = 0.5;
  double refineTolerance = 0.0;
  std::string id() const {
    char b[160];
    int n = std::snprintf(b, sizeof b, "res%.2f_cube%d_%s", resScale, cube,
                          std::string(toString(boundary)).c_str());
    if (method != bake::Method::Raster)
      n += std::snprintf(b + n, sizeof b - n, "_%s", std::string(bake::toString(method)).c_str());
    else if (lodErrorTexels != 0.5)
      n += std::snprintf(b + n, sizeof b - n, "_lod%g", lodErrorTexels);
    if (refineTolerance > 0) std::snprintf(b + n, sizeof b - n, "_refine%g", refineTolerance);
    return b;
  }
  bool isMethodStudy() const { return id() != plain().id(); }
  BakeConfig plain() const { return {resScale, cube, boundary}; }
};

struct BakedSet {
  BakeConfig config;
  std::filesystem::path dir;
  double bakeSeconds = 0;
  double rgba8Bytes = 0, floatBytes = 0;  // per field, mean
  size_t voxels = 0;
};

struct View {
  std::string camera;
  GBuffer gbuffer;
  AoImage truth;
  std::vector<uint8_t> selfPixel;  // the pixel lies on a fielded object
};

struct Row {
  std::string section, camera, engine;
  BakeConfig config;
  apply::ApplySettings settings;
  double bakeSeconds = 0, applyMs = 0, bytesPerField = 0;
  double voxels = 0;
  double simulatedMs = std::nan("");           // engines that simulate a target (spu: PS3 ms)
  double maxDiffFromReference = std::nan("");  // for engines other than the reference
  measure::ImageStats all, self, other;
};

AoImage masked(const AoImage& img, const std::vector<uint8_t>& keep, bool value) {
  AoImage out = img;
  for (size_t i = 0; i < out.valid.size(); ++i)
    if (static_cast<bool>(keep[i]) != value) out.valid[i] = 0.0f;
  return out;
}

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

Camera defaultCamera(const Scene& scene, glm::ivec2 size) {
  const Box b = scene.worldBounds();
  const glm::dvec3 c = b.center(), e = b.size();
  const double r = std::max(glm::length(e) * 0.5, 1e-6);
  std::ostringstream spec;
  spec.precision(17);
  const glm::dvec3 eye = c + glm::normalize(glm::dvec3(0.6, 0.8, 1.0)) * (2.2 * r);
  spec << "eye=" << eye.x << "," << eye.y << "," << eye.z << ";target=" << c.x << "," << c.y << ","
       << c.z << ";up=0,1,0;fov=50";
  return resolveCamera(scene, spec.str(), size.x, size.y);
}

class Sweep {
 public:
  Sweep(const Scene& scene, const ReportOptions& o) : scene_(scene), o_(o) {}

  void run() {
    std::filesystem::create_directories(o_.outDir / "fields");
    auto ctx = gl::createContext(o_.backend);
    glDescription_ = ctx->description();
    makeViews(*ctx);
    std::vector<BakeConfig> configs;
    if (o_.quick) {
      configs = {{1.0, 16, Boundary::Fade}, {1.0, 16, Boundary::Max}};
      configs.push_back({1.0, 16, Boundary::Fade, bake::Method::Raycast});
      defaultConfig_ = configs[0];
    } else {
      for (double s : {0.5, 1.0})
        for (int cube : {16, 32}) configs.push_back({s, cube, Boundary::Fade});
      configs.push_back({1.0, 32, Boundary::Max});
      defaultConfig_ = {1.0, 32, Boundary::Fade};
      // The other methods and the raster method's shortcuts, at the default resolution and cube.
      for (bake::Method m : {bake::Method::Naive, bake::Method::Raycast})
        configs.push_back({1.0, 32, Boundary::Fade, m});
      configs.push_back({1.0, 32, Boundary::Fade, bake::Method::Raster, 0.0});
      configs.push_back({1.0, 32, Boundary::Fade, bake::Method::Raster, 2.0});
      configs.push_back({1.0, 32, Boundary::Fade, bake::Method::Raster, 0.5, 0.02});
    }
    for (const BakeConfig& c : configs) sets_.push_back(bake(c));

    std::vector<EngineFactory> engines = {
        {"reference", [](gl::Context&) { return apply::makeReferenceEngine(); }, {}},
        {"gl", [](gl::Context& c) { return apply::makeGlEngine(c); }, {}}};
    for (const EngineFactory& e : o_.engines) engines.push_back(e);

    for (const BakedSet& set : sets_) {
      const bool isDefault = set.config.id() == defaultConfig_.id();
      if (set.config.isMethodStudy()) {  // error against bake time: one model, format and engine
        for (const View& v : views_)
          rows_.push_back(measure("method", set, v, apply::ApplySettings{}, engines[0], *ctx));
        continue;
      }
      for (const View& v : views_)
        for (OcclusionModel model : {OcclusionModel::Cap, OcclusionModel::Cone})
          for (apply::FieldFormat format : {apply::FieldFormat::Rgba8, apply::FieldFormat::Float})
            for (const EngineFactory& e : engines) {
              if (set.config.boundary != Boundary::Fade &&
                  (model != OcclusionModel::Cap || e.name != "reference"))
                continue;  // the boundary comparison needs one model and one engine
              if (!isDefault && e.name != "reference" && format != apply::FieldFormat::Rgba8)
                continue;
              if (e.name != "reference" && e.name != "gl" && format != apply::FieldFormat::Rgba8)
                continue;
              apply::ApplySettings s;
              s.model = model;
              s.format = format;
              rows_.push_back(measure(set.config.boundary == Boundary::Fade ? "sweep" : "boundary",
                                      set, v, s, e, *ctx));
            }
      if (isDefault) {
        for (double offset : {0.0, 0.25, 0.5, 1.0})
          for (apply::OffsetScope scope : {apply::OffsetScope::Self, apply::OffsetScope::All}) {
            if (offset == 0.0 && scope == apply::OffsetScope::All) continue;
            apply::ApplySettings s;
            s.normalOffset = offset;
            s.offsetScope = scope;
            for (const View& v : views_)
              rows_.push_back(measure("offset", set, v, s, engines[0], *ctx));
          }
      }
    }
    writeImages(*ctx);
    studyDecals();
    writeCsv();
    writeMarkdown();
    plot();
  }

 private:
  void makeViews(gl::Context& ctx) {
    std::vector<std::pair<std::string, Camera>> cameras;
    for (size_t i = 0; i < scene_.cameras().size(); ++i)
      if (scene_.cameras()[i].node >= 0)
        cameras.emplace_back(scene_.cameras()[i].name,
                             resolveCamera(scene_, std::to_string(i), o_.size.x, o_.size.y));
    if (cameras.empty()) cameras.emplace_back("auto", defaultCamera(scene_, o_.size));
    if (o_.quick && cameras.size() > 1) cameras.resize(1);
    std::vector<uint8_t> fieldedNode(scene_.nodes().size(), 0);
    for (size_t n = 0; n < scene_.nodes().size(); ++n)
      if (scene_.nodes()[n].field)
        for (size_t m = 0; m < scene_.nodes().size(); ++m)
          if (scene_.isInObject(static_cast<int>(m), static_cast<int>(n))) fieldedNode[m] = 1;
    for (auto& [name, cam] : cameras) {
      View v;
      v.camera = name;
      v.gbuffer = renderGBuffer(ctx, scene_, cam);
      measure::TruthOptions t;
      t.rays = o_.rays;
      const auto start = Clock::now();
      v.truth = measure::computeTruth(scene_, v.gbuffer, t);
      truthSeconds_ += secondsSince(start);
      v.selfPixel.resize(v.gbuffer.pixels());
      for (size_t i = 0; i < v.gbuffer.pixels(); ++i)
        v.selfPixel[i] =
            v.gbuffer.objectId[i] < fieldedNode.size() && fieldedNode[v.gbuffer.objectId[i]];
      views_.push_back(std::move(v));
    }
  }

  BakedSet bake(const BakeConfig& c) {
    BakedSet set;
    set.config = c;
    set.dir = o_.outDir / "fields" / c.id();
    bake::BakeOptions b;
    b.outDir = set.dir;
    b.resScale = c.resScale;
    b.cube = c.cube;
    b.boundary = c.boundary;
    b.method = c.method;
    b.lodErrorTexels = c.lodErrorTexels;
    b.refineTolerance = c.refineTolerance;
    b.backend = o_.backend;
    const auto start = Clock::now();
    const bake::BakeSummary summary = bake::bakeScene(scene_, b);
    set.bakeSeconds = secondsSince(start);
    set.voxels = summary.voxels;
    if (summary.entries.empty())
      throw Error(scene_.displayName() +
                  ": no node carries extras.aofield or extras.aodecal; nothing to report");
    size_t fields = 0;
    for (const ManifestEntry& e : summary.entries) {
      if (e.kind != "field") continue;  // decals have their own section
      set.rgba8Bytes +=
          static_cast<double>(std::filesystem::file_size(set.dir / e.files.at("runtime")));
      const auto& r = e.settings.at("res");
      set.floatBytes += 16.0 * r[0].get<double>() * r[1].get<double>() * r[2].get<double>();
      ++fields;
    }
    set.rgba8Bytes /= std::max<size_t>(fields, 1);
    set.floatBytes /= std::max<size_t>(fields, 1);
    return set;
  }

  Row measure(const std::string& section, const BakedSet& set, const View& v,
              const apply::ApplySettings& s, const EngineFactory& e, gl::Context& ctx) {
    Row r;
    r.section = section;
    r.camera = v.camera;
    r.engine = e.name;
    r.config = set.config;
    r.settings = s;
    r.bakeSeconds = set.bakeSeconds;
    r.voxels = static_cast<double>(set.voxels);
    r.bytesPerField = s.format == apply::FieldFormat::Rgba8 ? set.rgba8Bytes : set.floatBytes;
    const apply::FieldSet fields = apply::loadFieldSet(scene_, set.dir, s.format);
    std::unique_ptr<apply::Engine> engine = e.make(ctx);
    engine->prepare(v.gbuffer, fields, s);
    AoImage ao = engine->run();
    std::vector<double> ms;
    for (int i = 0; i < 3; ++i) {
      const auto start = Clock::now();
      engine->run(ao);
      ms.push_back(secondsSince(start) * 1e3);
    }
    std::sort(ms.begin(), ms.end());
    r.applyMs = ms[1];
    if (e.simulatedMs) r.simulatedMs = e.simulatedMs(*engine);
    if (e.name != "reference") {
      auto reference = apply::makeReferenceEngine();
      reference->prepare(v.gbuffer, fields, s);
      r.maxDiffFromReference =
          measure::compare(ao, reference->run(), measure::CompareOptions{}).max;
    }
    measure::CompareOptions c;
    c.occludedBelow = 0.999;
    r.all = measure::compare(ao, v.truth, c);
    r.self = measure::compare(masked(ao, v.selfPixel, true), masked(v.truth, v.selfPixel, true), c);
    r.other =
        measure::compare(masked(ao, v.selfPixel, false), masked(v.truth, v.selfPixel, false), c);
    return r;
  }

  void studyDecals() {
    std::vector<DecalStudyView> views;
    for (const View& v : views_) views.push_back({v.camera, &v.gbuffer, &v.truth});
    for (const BakedSet& s : sets_)
      if (s.config.id() == defaultConfig_.id())
        decals_ = report::studyDecals(scene_, views, s.dir, o_.outDir, o_.backend);
    if (!decals_.csv.empty()) writeFileAtomically(o_.outDir / "decals.csv", decals_.csv);
  }

  void writeImages(gl::Context&) {
    const BakedSet* set = nullptr;
    for (const BakedSet& s : sets_)
      if (s.config.id() == defaultConfig_.id()) set = &s;
    const View& v = views_.front();
    const apply::ApplySettings s;
    const apply::FieldSet fields = apply::loadFieldSet(scene_, set->dir, s.format);
    auto engine = apply::makeReferenceEngine();
    engine->prepare(v.gbuffer, fields, s);
    const AoImage ao = engine->run();
    ao.writePng(o_.outDir / "ao.png");
    ao.write(o_.outDir / "ao.exr");
    v.truth.writePng(o_.outDir / "truth.png");
    v.truth.write(o_.outDir / "truth.exr");
    writeErrorHeatmap(ao, v.truth, 0.1, o_.outDir / "error.png");
  }

  void writeCsv() {
    std::ostringstream out;
    out << "section,camera,engine,res_scale,cube,boundary,model,format,normal_offset,offset_scope,"
           "bake_s,apply_ms,"
           "bytes_per_field,mae,rmse,bias,p99,max,count,mae_self,mae_other,simulated_ms,max_diff_"
           "reference,method,"
           "lod_error,refine,voxels\n";
    for (const Row& r : rows_) {
      out << r.section << "," << r.camera << "," << r.engine << "," << r.config.resScale << ","
          << r.config.cube << "," << toString(r.config.boundary) << ","
          << apply::toString(r.settings.model) << "," << apply::toString(r.settings.format) << ","
          << r.settings.normalOffset << "," << apply::toString(r.settings.offsetScope) << ","
          << fmt(r.bakeSeconds, 3) << "," << fmt(r.applyMs, 3) << "," << fmt(r.bytesPerField, 0)
          << "," << fmt(r.all.mae, 5) << "," << fmt(r.all.rmse, 5) << "," << fmt(r.all.bias, 5)
          << "," << fmt(r.all.p99, 5) << "," << fmt(r.all.max, 5) << "," << r.all.count << ","
          << fmt(r.self.mae, 5) << "," << fmt(r.other.mae, 5) << "," << fmt(r.simulatedMs, 4) << ","
          << fmt(r.maxDiffFromReference, 5) << "," << bake::toString(r.config.method) << ","
          << r.config.lodErrorTexels << "," << r.config.refineTolerance << "," << r.voxels << "\n";
    }
    writeFileAtomically(o_.outDir / "results.csv", out.str());
  }

  void writeMarkdown() {
    std::ostringstream md;
    md << "# AO field report: " << scene_.displayName() << "\n\n";
    md << "Truth: Embree, " << o_.rays
       << " cosine-weighted rays per pixel, occluders = the fielded objects ("
       << fmt(truthSeconds_, 1) << " s for " << views_.size() << " camera(s)). Images " << o_.size.x
       << "x" << o_.size.y << ". GL: " << glDescription_ << ".\n";
    md << "Errors are against truth over pixels where either image is below 0.999 (MAE, RMSE, bias "
          "= mean of "
          "field - truth, p99 and max of |error|); `self` = pixels on fielded objects, `other` = "
          "the rest.\n\n";
    md << "Defaults: cap model, RGBA8 fields, normal offset 0.5 voxel on the field's own pixels, "
          "fade boundary, "
          "cube 32, authored resolution.\n\n";
    md << "## Sweep: resolution, cubemap, model, format, engine\n\n";
    md << "| camera | res scale | cube | model | format | engine | bake s | apply ms | bytes/field "
          "| MAE | RMSE | bias | "
          "p99 | max | MAE self | MAE other "
          "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows_)
      if (r.section == "sweep")
        md << "| " << r.camera << " | " << r.config.resScale << " | " << r.config.cube << " | "
           << apply::toString(r.settings.model) << " | " << apply::toString(r.settings.format)
           << " | " << r.engine << " | " << fmt(r.bakeSeconds, 2) << " | " << fmt(r.applyMs, 2)
           << " | " << fmt(r.bytesPerField, 0) << " | " << fmt(r.all.mae) << " | "
           << fmt(r.all.rmse) << " | " << fmt(r.all.bias) << " | " << fmt(r.all.p99) << " | "
           << fmt(r.all.max) << " | " << fmt(r.self.mae) << " | " << fmt(r.other.mae) << " |\n";
    bool anySimulated = false;
    for (const Row& r : rows_) anySimulated |= std::isfinite(r.simulatedMs);
    if (anySimulated) {
      md << "\n## Simulated target time (spu: PS3 SPUs at 3.2 GHz, from the timing model)\n\n";
      md << "Host ms is the median of 3 runs of the apply on this machine; max diff is the largest "
            "per-pixel "
            "difference from the reference engine.\n\n";
      md << "| camera | res scale | cube | model | engine | simulated ms | host ms | max diff from "
            "reference | MAE | "
            "MAE self | MAE other |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
      for (const Row& r : rows_)
        if (r.section == "sweep" && std::isfinite(r.simulatedMs))
          md << "| " << r.camera << " | " << r.config.resScale << " | " << r.config.cube << " | "
             << apply::toString(r.settings.model) << " | " << r.engine << " | "
             << fmt(r.simulatedMs, 3) << " | " << fmt(r.applyMs, 2) << " | "
             << fmt(r.maxDiffFromReference, 5) << " | " << fmt(r.all.mae) << " | "
             << fmt(r.self.mae) << " | " << fmt(r.other.mae) << " |\n";
    }
    md << "\n## Bake method and shortcuts: error against bake time (cap, RGBA8, reference)\n\n";
    md << "At the default resolution and cube. raster is the default method (lod error 0.5 texels, "
          "no "
          "refinement); naive renders six faces per voxel and reads every texel back; raycast "
          "casts one Embree "
          "ray per cubemap texel centre; lod error and refine are the raster method's shortcuts "
          "(`--lod-error`, `--refine`). Bake seconds include the decals, which every row bakes "
          "alike.\n\n";
    md << "| camera | method | lod error | refine | bake s | voxels/s | MAE | RMSE | MAE self | "
          "MAE other |\n"
          "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows_)
      if ((r.section == "method" ||
           (r.section == "sweep" && r.config.id() == defaultConfig_.id() &&
            r.engine == "reference" && r.settings.model == OcclusionModel::Cap &&
            r.settings.format == apply::FieldFormat::Rgba8)))
        md << "| " << r.camera << " | " << bake::toString(r.config.method) << " | "
           << (r.config.method == bake::Method::Raster ? fmt(r.config.lodErrorTexels, 2) : "-")
           << " | "
           << (r.config.method == bake::Method::Raster ? fmt(r.config.refineTolerance, 3) : "-")
           << " | " << fmt(r.bakeSeconds, 2) << " | "
           << fmt(r.bakeSeconds > 0 ? r.voxels / r.bakeSeconds : 0.0, 0) << " | " << fmt(r.all.mae)
           << " | " << fmt(r.all.rmse) << " | " << fmt(r.self.mae) << " | " << fmt(r.other.mae)
           << " |\n";
    md << "\n## Normal offset (cap, RGBA8, reference, default bake)\n\n";
    md << "| camera | offset (voxels) | applied to | MAE self | MAE other | MAE all "
          "|\n|---|---|---|---|---|---|\n";
    for (const Row& r : rows_)
      if (r.section == "offset")
        md << "| " << r.camera << " | " << r.settings.normalOffset << " | "
           << apply::toString(r.settings.offsetScope) << " | " << fmt(r.self.mae) << " | "
           << fmt(r.other.mae) << " | " << fmt(r.all.mae) << " |\n";
    md << "\n## Boundary treatment (cap, reference)\n\n";
    md << "| camera | boundary | format | MAE self | MAE other | MAE all "
          "|\n|---|---|---|---|---|---|\n";
    for (const Row& r : rows_)
      if ((r.section == "boundary" ||
           (r.section == "sweep" && r.config.id() == defaultConfig_.id())) &&
          r.engine == "reference" && r.settings.model == OcclusionModel::Cap)
        md << "| " << r.camera << " | " << toString(r.config.boundary) << " | "
           << apply::toString(r.settings.format) << " | " << fmt(r.self.mae) << " | "
           << fmt(r.other.mae) << " | " << fmt(r.all.mae) << " |\n";
    if (!decals_.markdown.empty()) md << "\n" << decals_.markdown;
    md << "\n## Plots and images\n\n![error against bake time](error_vs_bake_time.png)\n"
          "![error against apply time](error_vs_apply_time.png)\n\n"
          "Default settings, first camera: ![AO](ao.png) ![truth](truth.png) ![|error|, black 0 to "
          "white 0.1](error.png)\n";
    writeFileAtomically(o_.outDir / "report.md", md.str());
  }

  void plot() {
    const std::string script = AOFIELD_SOURCE_DIR "/scripts/plot_report.py";
    const std::string cmd = "/usr/bin/python3 '" + script + "' '" + o_.outDir.string() + "'";
    if (std::system(cmd.c_str()) != 0)
      throw Error("report: plotting failed (" + cmd + "); is python3-matplotlib installed?");
  }

  const Scene& scene_;
  const ReportOptions& o_;
  std::string glDescription_;
  double truthSeconds_ = 0;
  BakeConfig defaultConfig_{1.0, 32, Boundary::Fade};
  std::vector<View> views_;
  std::vector<BakedSet> sets_;
  std::vector<Row> rows_;
  DecalStudy decals_;
};

}  // namespace

void writeReport(const Scene& scene, const ReportOptions& options) {
  // Everything is written into a staging directory inside the report's and moved into place
  // at the end, report.md last: a failed report leaves the directory as it was.
  StagedDirectory staged(options.outDir);
  ReportOptions o = options;
  o.outDir = staged.staging();
  staged.fill([&] { Sweep(scene, o).run(); });
  staged.commit("report.md");
}

}  // namespace aof::report
