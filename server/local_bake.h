// A shard's share baked on this machine: `aofield bake` itself (bakeScene) on the share's
// nodes, with the shard recorded in the manifest.  An empty share still writes its (empty)
// manifest, so that --merge can tell a finished shard from a missing one.
#pragma once

#include <vector>

#include "bake_gl/bake_scene.h"
#include "server/shard.h"

namespace aof::server {

// `all` is the whole bake's plan, `share` the shard's part of it (in the same order).
bake::BakeSummary bakeShareLocally(const Scene& scene, const std::vector<bake::ObjectPlan>& all,
                                   const std::vector<bake::ObjectPlan>& share, const Shard& shard,
                                   bake::BakeOptions options);

}  // namespace aof::server
