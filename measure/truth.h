// Ground-truth ambient occlusion of a G-buffer by ray tracing: per surface pixel, the
// fraction of cosine-weighted hemisphere rays that escape the chosen occluders.  This is
// the reference the baked fields and decals are measured against (docs/truth.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/gbuffer.h"
#include "base/scene.h"

namespace aof::measure {

struct TruthOptions {
  enum class Occluders {
    Baked,  // the baked nodes (below), with their subtrees
    All,    // every mesh of the default scene
  };
  int rays = 256;  // per pixel, 1..1e6
  Occluders occluders = Occluders::Baked;
  // The baked nodes, by name, as `aofield bake --object` names them; empty: the nodes that
  // carry extras.aofield or extras.aodecal.
  std::vector<std::string> objects;
  uint64_t seed = 1;
  int threads = 0;  // 0: std::thread::hardware_concurrency()
};

// Throws aof::Error naming the first of options.objects that no node of the scene is named.
void checkObjectsNamed(const Scene& scene, const TruthOptions& options);

// The occluders' triangles in world space (checkObjectsNamed first).
TriangleMesh occluderGeometry(const Scene& scene, const TruthOptions& options);

// True when `Baked` selects nothing: no object named and no node carrying extras.aofield or
// extras.aodecal.  The occluders are then every mesh (a scene that declares no field or decal
// was baked with --object naming its meshes, or not at all).
bool bakedOccludersUndeclared(const Scene& scene, const TruthOptions& options);

// AO = 1 - hits / rays on surface pixels (valid = 1, stdErr = sqrt(p (1 - p) / rays) with
// p = hits / rays); background pixels and pixels without a finite non-zero normal get AO = 1,
// valid = 0, stdErr = 0.  The result depends only on the inputs and the seed, not on the
// thread count.  Throws aof::Error on bad options or an inconsistent G-buffer.
AoImage computeTruth(const Scene& scene, const GBuffer& gbuffer, const TruthOptions& options);

}  // namespace aof::measure
