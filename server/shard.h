// `aofield bake --shard K/N`: a deterministic share of a scene's objects, so that N machines
// (a GNU parallel or Slurm array job) each bake one share and `--merge` joins them.  Objects
// are dealt largest first to the least-loaded shard; every machine computes the same deal
// from the same scene and options.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bake_gl/bake_scene.h"

namespace aof::server {

struct Shard {
  int index = 1;  // 1..count
  int count = 1;
};

Shard parseShard(const std::string& text);  // "K/N"; throws aof::Error naming --shard

// The shard (1-based) of each plan: by estimated work (voxels x cube^2), largest first,
// ties broken by node name, each to the shard with the least work so far (ties: the lower);
// nodes whose file names clash go to one shard.
std::vector<int> dealShards(const std::vector<bake::ObjectPlan>& plans, int count);
std::vector<bake::ObjectPlan> shareOf(const std::vector<bake::ObjectPlan>& plans,
                                      const Shard& shard);

// Recorded as manifest.settings.shard: {"index", "count", "objects": every node of the whole
// bake, in order (fields, then decals), "plan": a SHA-256 over every object's bake key (its
// geometry, resolution, box, cube and the bake's settings: bakeKey, decalBakeKey)}, which is
// what --merge checks a set of shards against: shards baked with other --res, --cube,
// --padding or decal options than their siblings have another plan.
nlohmann::json shardJson(const Shard& shard, const std::vector<bake::ObjectPlan>& all,
                         const std::vector<bake::DecalPlan>& decals,
                         const bake::BakeOptions& options);

// Decals are cheap next to fields (one height-field draw each): shard 1 bakes all of them.
inline bool shardBakesDecals(const Shard& shard) {
  return shard.index == 1;
}

}  // namespace aof::server
