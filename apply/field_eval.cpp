#include "apply/field_eval.h"

#include <algorithm>
#include <cmath>

namespace aof::apply {

std::optional<OcclusionModel> parseModel(std::string_view s) {
  if (s == "cone") return OcclusionModel::Cone;
  if (s == "cap") return OcclusionModel::Cap;
  return std::nullopt;
}
std::optional<OffsetScope> parseOffsetScope(std::string_view s) {
  if (s == "self") return OffsetScope::Self;
  if (s == "all") return OffsetScope::All;
  return std::nullopt;
}
std::optional<FieldFormat> parseFieldFormat(std::string_view s) {
  if (s == "rgba8") return FieldFormat::Rgba8;
  if (s == "float") return FieldFormat::Float;
  return std::nullopt;
}
std::string_view toString(OcclusionModel m) {
  return m == OcclusionModel::Cone ? "cone" : "cap";
}
std::string_view toString(OffsetScope s) {
  return s == OffsetScope::Self ? "self" : "all";
}
std::string_view toString(FieldFormat f) {
  return f == FieldFormat::Rgba8 ? "rgba8" : "float";
}

namespace {

glm::dvec4 texel(const FieldInstance& f, int x, int y, int z) {
  if (f.format == FieldFormat::Rgba8) {
    const uint8_t* t = f.rgba8.texel(x, y, z);
    return glm::dvec4(t[0], t[1], t[2], t[3]) / 255.0;
  }
  return glm::dvec4(f.voxels[(static_cast<size_t>(z) * f.res.y + y) * f.res.x + x]);
}

}  // namespace

ConeSample sampleField(const FieldInstance& f, const glm::dvec3& gIn) {
  int i0[3], i1[3];
  double t[3];
  for (int c = 0; c < 3; ++c) {
    const double g = std::clamp(gIn[c], 0.0, static_cast<double>(f.res[c] - 1));
    i0[c] = std::min(static_cast<int>(std::floor(g)), f.res[c] - 1);
    i1[c] = std::min(i0[c] + 1, f.res[c] - 1);
    t[c] = g - i0[c];
  }
  glm::dvec4 v(0.0);
  for (int k = 0; k < 8; ++k) {
    const int x = (k & 1) ? i1[0] : i0[0], y = (k & 2) ? i1[1] : i0[1], z = (k & 4) ? i1[2] : i0[2];
    const double w =
        ((k & 1) ? t[0] : 1 - t[0]) * ((k & 2) ? t[1] : 1 - t[1]) * ((k & 4) ? t[2] : 1 - t[2]);
    v += w * texel(f, x, y, z);
  }
  ConeSample s;
  s.axis = f.format == FieldFormat::Rgba8 ? glm::dvec3(v) * 2.0 - 1.0 : glm::dvec3(v);
  s.A = v.w;
  return s;
}

double fieldOcclusion(const FieldInstance& f, const glm::dvec3& p, const glm::dvec3& n, bool self,
                      const ApplySettings& s) {
  const glm::dvec3 q = glm::dvec3(f.objectFromWorld * glm::dvec4(p, 1.0));
  if (!f.box.contains(q)) return 0.0;
  const glm::dvec3 voxel = f.voxelSize();
  glm::dvec3 g = (q - f.box.min) / voxel - 0.5;
  if (s.normalOffset != 0.0 && (self || s.offsetScope == OffsetScope::All)) {
    // The normal as a displacement in voxel units: k voxels along it, whatever the scale.
    const glm::dvec3 v = (glm::dmat3(f.objectFromWorld) * n) / voxel;
    const double len = glm::length(v);
    if (len > 0.0 && std::isfinite(len))
      g += s.normalOffset * v / len;  // a non-finite normal gets no offset
  }
  const ConeSample c = sampleField(f, g);
  const glm::dvec3 axisWorld = glm::dmat3(f.worldFromObject) * c.axis;
  const double len = glm::length(axisWorld);
  // A zero axis (nothing seen, or axes that cancel) has no direction: treat the cone as
  // lying on the horizon, where both models stay finite.
  const double cosB =
      (glm::length(c.axis) > kShortestAxis && len > 0.0) ? glm::dot(n, axisWorld) / len : 0.0;
  return occlusion(s.model, c.A, cosB);
}

}  // namespace aof::apply
