#include "bake_gl/decal_baker.h"

#include <algorithm>
#include <bit>
#include <chrono>

#include "bake_gl/decal_fixup.h"
#include "bake_gl/decal_heightfield.h"
#include "bake_gl/decal_occlusion.h"

namespace aof::bake {

std::string_view toString(DecalMethod m) {
  return m == DecalMethod::Raycast ? "raycast" : "heightfield";
}

std::optional<DecalMethod> parseDecalMethod(std::string_view s) {
  if (s == "heightfield") return DecalMethod::HeightField;
  if (s == "raycast") return DecalMethod::Raycast;
  return std::nullopt;
}

DecalBakeResult bakeDecal(gl::Context& ctx, const DecalBakeRequest& r) {
  const auto start = std::chrono::steady_clock::now();
  const DecalPlan& p = *r.plan;
  DecalBakeResult out;
  // At most 2048 height-map texels per axis (64 MiB of RGBA32F): large decals oversample less.
  out.heightFieldRes =
      glm::max(p.res, glm::min(p.res * std::max(1, r.oversample), glm::ivec2(2048)));
  const HeightField h = renderHeightField(ctx, p.worldGeometry, p.worldFrame, out.heightFieldRes);
  DecalLayers layers =
      r.method == DecalMethod::Raycast
          ? traceDecalRays(p.worldGeometry, h, p.worldFrame, p.res, r.rays, r.threads)
          : integrateHeightField(h, p.worldFrame, p.res, r.azimuths, r.threads);
  for (uint8_t bits : layers.interior) out.interiorTexels += std::popcount(bits);
  if (r.fillInterior) fillInteriorTexels(layers);

  DecalImage& d = out.image;
  d.res = p.res;
  d.frame = p.objectFrame;
  d.boundary = r.boundary;
  d.method = std::string(toString(r.method));
  d.layers = std::move(layers.occlusion);
  applyDecalBoundary(d);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace aof::bake
