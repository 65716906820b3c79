// Scenes the engine tests share: each baked once per test process (small fields, the
// raycast baker) and rendered to small G-buffers with one GL context.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>

#include "apply/engine.h"
#include "apply/field_set.h"
#include "base/gbuffer.h"
#include "base/scene.h"
#include "spu_sim/spu_engine.h"

namespace aof::spu::test {

struct BakedScene {
  Scene scene;
  std::filesystem::path fields;
};

// "street" (camera StreetView), "sphere_plane", "box_plane" (camera "0").
const BakedScene& bakedScene(const std::string& name);
std::string defaultCamera(const std::string& name);
GBuffer renderGBuffer(const BakedScene& baked, const std::string& camera, int width, int height);

AoImage referenceAo(const GBuffer& g, const apply::FieldSet& fields, const apply::ApplySettings& s);

// Largest |a - b| over the pixels both mark valid; counts where the valid masks differ.
struct Difference {
  double worst = 0;
  std::size_t compared = 0, maskMismatches = 0;
};
Difference difference(const AoImage& a, const AoImage& b);

// Runs the prepared engine and expects a LocalStoreOverflow whose message holds every part.
void expectOverflowNaming(SpuEngine& engine, std::initializer_list<const char*> parts);

}  // namespace aof::spu::test

namespace aof::spu::test {

// An RGBA8 field over `node` made without baking: the exact cone of a sphere of `radius` at
// world `centre` (A = 1 - cos of its half-angle, axis towards it), A = 0 on the outer shell
// as a fade bake leaves it. Any resolution, e.g. 64^3 = 1 MiB, more than a local store.
apply::FieldInstance sphereConeField(const Scene& scene, const std::string& node, const Box& box,
                                     glm::ivec3 res, const glm::dvec3& centre, double radius);

}  // namespace aof::spu::test
