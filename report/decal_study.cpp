#include "report/decal_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "apply/decal_eval.h"
#include "apply/engine.h"
#include "bake_gl/bake_scene.h"

namespace aof::report {
namespace {

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

struct Baked {
  apply::FieldSet set;
  double seconds = 0;
};

Baked bakeVariant(const Scene& scene, const std::string& node, const std::filesystem::path& dir,
                  bake::BakeOptions o) {
  o.objects = {node};
  o.outDir = dir;
  const auto start = std::chrono::steady_clock::now();
  bake::bakeScene(scene, o);
  Baked b;
  b.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  b.set = apply::loadFieldSet(scene, dir, apply::FieldFormat::Rgba8);
  return b;
}

// The largest field resolution, in the proportions of `box`, whose runtime RGBA8 texture
// takes at most `bytes`.
glm::ivec3 fieldResForBytes(const glm::dvec3& size, double bytes) {
  const double k = std::cbrt(bytes / 4.0 / (size.x * size.y * size.z));
  glm::ivec3 r;
  for (int c = 0; c < 3; ++c)
    r[c] = std::clamp(static_cast<int>(std::floor(k * size[c])), 1, kMaxFieldRes);
  auto cost = [](const glm::ivec3& v) {
    return static_cast<double>(runtimeRowPitch(v.x)) * v.y * v.z;
  };
  while (cost(r) > bytes && (r.x > 1 || r.y > 1 || r.z > 1)) {
    int c = 0;
    for (int i = 1; i < 3; ++i)
      if (r[i] > r[c]) c = i;
    --r[c];
  }
  return r;
}

// The report's default set with this node's decal replaced by `variant`'s object.
apply::FieldSet withVariant(const apply::FieldSet& base, const std::string& node,
                            const apply::FieldSet& variant) {
  apply::FieldSet out;
  for (const auto& f : base.fields)
    if (f.node != node) out.fields.push_back(f);
  for (const auto& d : base.decals)
    if (d.node != node) out.decals.push_back(d);
  for (const auto& f : variant.fields) out.fields.push_back(f);
  for (const auto& d : variant.decals) out.decals.push_back(d);
  return out;
}

AoImage applyReference(const DecalStudyView& v, const apply::FieldSet& set,
                       const apply::ApplySettings& s = {}) {
  auto e = apply::makeReferenceEngine();
  e->prepare(*v.gbuffer, set, s);
  return e->run();
}

struct Mean {
  double sum = 0;
  size_t n = 0;
  void add(double v) { sum += v, ++n; }
  double value() const { return n ? sum / n : std::numeric_limits<double>::quiet_NaN(); }
};

}  // namespace

DecalStudy studyDecals(const Scene& scene, std::span<const DecalStudyView> views,
                       const std::filesystem::path& fieldsDir, const std::filesystem::path& outDir,
                       gl::Backend backend) {
  DecalStudy study;
  std::vector<int> decalNodes;
  for (size_t i = 0; i < scene.nodes().size(); ++i)
    if (scene.nodes()[i].decal && scene.nodes()[i].inScene)
      decalNodes.push_back(static_cast<int>(i));
  if (decalNodes.empty() || views.empty()) return study;

  const apply::FieldSet base = apply::loadFieldSet(scene, fieldsDir, apply::FieldFormat::Rgba8);
  std::ostringstream md, csv;
  csv << "decal,camera,res_u,res_v,dxt5_bytes,bake_s,pixels,mae_decal,field_res,field_bytes,field_"
         "bake_s,mae_field,"
         "mae_raycast,ring_pixels,ring_mae_raw_interior,ring_mae_filled,own_pixels,own_mae_decal_"
         "applied,"
         "own_mae_skipped\n";
  md << "## Decals\n\n"
        "Each decal against truth on the receivers it covers (its region, the object's own pixels "
        "left out), "
        "applied with the default bake's fields (reference engine, RGBA8 / DXT5): the decal as "
        "baked (height-field "
        "integration, interior fill); a field of at most the same bytes for the same object over "
        "the same margin; "
        "the decal from Embree rays (`--decal-method raycast`, 256 rays). The talk's artifacts "
        "before and after: "
        "**halo** = the region's pixels the raw interior changes (`--decal-interior keep` against "
        "`fill`); "
        "**own sides** = the object's own pixels with the decal applied to them (`--decal-self "
        "apply`) against "
        "skipped (docs/decals.md).\n\n"
        "| decal | camera | res | DXT5 bytes | bake s | px | MAE decal | field res | field bytes | "
        "MAE field | MAE "
        "raycast | halo px | halo MAE before | halo MAE after | own px | own MAE before | own MAE "
        "after |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  bool wroteImages = false;
  for (int node : decalNodes) {
    const std::string& name = scene.nodes()[node].name;
    const std::filesystem::path dir = outDir / "decals";
    bake::BakeOptions o;
    o.backend = backend;
    o.threads = 2;
    const Baked plain = bakeVariant(scene, name, dir / (name + "_default"), o);
    if (plain.set.decals.empty()) continue;
    const apply::DecalInstance& decal = plain.set.decals[0];
    o.decalFillInterior = false;
    const Baked raw = bakeVariant(scene, name, dir / (name + "_raw_interior"), o);
    o.decalFillInterior = true;
    o.decalMethod = bake::DecalMethod::Raycast;
    const Baked rays = bakeVariant(scene, name, dir / (name + "_raycast"), o);
    o.decalMethod = bake::DecalMethod::HeightField;
    // A field over the same margin, as many voxels as the decal's bytes allow.
    const bake::DecalPlan plan = bake::planDecal(scene, node, {});
    const double scale =
        std::cbrt(std::abs(glm::determinant(glm::dmat3(scene.nodes()[node].world))));
    o.decalsAsFields = true;
    o.padding = plan.margin / scale;
    o.res = fieldResForBytes(plan.objectGeometry.bounds().expanded(*o.padding).size(),
                             static_cast<double>(decal.bytes));
    const Baked field = bakeVariant(scene, name, dir / (name + "_field"), o);
    const apply::FieldInstance& f = field.set.fields.at(0);

    const apply::FieldSet sets[4] = {
        withVariant(base, name, plain.set), withVariant(base, name, raw.set),
        withVariant(base, name, rays.set), withVariant(base, name, field.set)};
    for (const DecalStudyView& v : views) {
      const GBuffer& g = *v.gbuffer;
      AoImage ao[4];
      for (int k = 0; k < 4; ++k) ao[k] = applyReference(v, sets[k]);
      apply::ApplySettings onSelf;
      onSelf.decalOnSelf = true;
      const AoImage applied = applyReference(v, sets[0], onSelf);
      Mean err[4], ringRaw, ringFilled, ownApplied, ownSkipped;
      for (int y = 0; y < g.height(); ++y)
        for (int x = 0; x < g.width(); ++x) {
          const size_t i = g.index(x, y);
          if (ao[0].valid[i] < 0.5f || v.truth->valid[i] < 0.5f) continue;
          const double truth = v.truth->ao[i];
          const bool self = g.objectId[i] < decal.isSelf.size() && decal.isSelf[g.objectId[i]];
          if (self) {
            ownApplied.add(std::abs(applied.ao[i] - truth));
            ownSkipped.add(std::abs(ao[0].ao[i] - truth));
            continue;
          }
          const glm::dvec3 q =
              glm::dvec3(decal.decalFromWorld * glm::dvec4(g.worldPoint(x, y), 1.0));
          if (!(q.x >= 0 && q.x <= 1 && q.y >= 0 && q.y <= 1 && q.z >= -kDecalBelow && q.z <= 1))
            continue;
          for (int k = 0; k < 4; ++k) err[k].add(std::abs(ao[k].ao[i] - truth));
          if (std::abs(ao[1].ao[i] - ao[0].ao[i]) > 1e-3) {
            ringRaw.add(std::abs(ao[1].ao[i] - truth));
            ringFilled.add(std::abs(ao[0].ao[i] - truth));
          }
        }
      if (err[0].n == 0 && ownSkipped.n == 0) continue;  // not in this view
      const std::string res = std::to_string(decal.res.x) + "x" + std::to_string(decal.res.y);
      const std::string fres =
          std::to_string(f.res.x) + "x" + std::to_string(f.res.y) + "x" + std::to_string(f.res.z);
      md << "| " << name << " | " << v.camera << " | " << res << " | " << decal.bytes << " | "
         << fmt(plain.seconds, 2) << " | " << err[0].n << " | " << fmt(err[0].value()) << " | "
         << fres << " | " << f.bytes << " | " << fmt(err[3].value()) << " | " << fmt(err[2].value())
         << " | " << ringRaw.n << " | " << fmt(ringRaw.value()) << " | " << fmt(ringFilled.value())
         << " | " << ownSkipped.n << " | " << fmt(ownApplied.value()) << " | "
         << fmt(ownSkipped.value()) << " |\n";
      csv << name << "," << v.camera << "," << decal.res.x << "," << decal.res.y << ","
          << decal.bytes << "," << fmt(plain.seconds, 3) << "," << err[0].n << ","
          << fmt(err[0].value(), 5) << "," << fres << "," << f.bytes << "," << fmt(field.seconds, 3)
          << "," << fmt(err[3].value(), 5) << "," << fmt(err[2].value(), 5) << "," << ringRaw.n
          << "," << fmt(ringRaw.value(), 5) << "," << fmt(ringFilled.value(), 5) << ","
          << ownSkipped.n << "," << fmt(ownApplied.value(), 5) << "," << fmt(ownSkipped.value(), 5)
          << "\n";
      if (!wroteImages && ringRaw.n > 0) {
        ao[1].writePng(outDir / "decal_halo_before.png");
        ao[0].writePng(outDir / "decal_halo_after.png");
        study.images = {"decal_halo_before.png", "decal_halo_after.png"};
        wroteImages = true;
      }
    }
  }
  if (wroteImages)
    md << "\nHalo, first decal that shows one (raw interior, then filled): "
          "![before](decal_halo_before.png) "
          "![after](decal_halo_after.png)\n";
  study.markdown = md.str();
  study.csv = csv.str();
  return study;
}

}  // namespace aof::report
