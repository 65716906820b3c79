#include "server/local_bake.h"

#include "base/atomic_file.h"
#include "base/error.h"

namespace aof::server {

bake::BakeSummary bakeShareLocally(const Scene& scene, const std::vector<bake::ObjectPlan>& all,
                                   const std::vector<bake::ObjectPlan>& share, const Shard& shard,
                                   bake::BakeOptions options) {
  const std::vector<bake::DecalPlan> decals = bake::planDecals(scene, options);
  const nlohmann::json shardInfo = shardJson(shard, all, decals, options);
  const bool withDecals = shardBakesDecals(shard) && !decals.empty();
  if (share.empty() && !withDecals) {
    StagedDirectory out(options.outDir);
    Manifest m;
    m.toolVersion = toolVersion();
    m.inputFile = scene.displayName();
    m.inputHash = scene.contentHash();
    m.settings = bake::bakeSettingsJson(options);
    m.settings["gl_context"] = "";
    m.settings["shard"] = shardInfo;
    out.fill([&] { m.write(out.staging() / "manifest.json"); });
    out.commit("manifest.json");
    return {};
  }
  options.objects.clear();
  for (const bake::ObjectPlan& p : share) options.objects.push_back(p.name);
  if (withDecals)
    for (const bake::DecalPlan& d : decals) options.objects.push_back(d.name);
  // A file name depends on which other nodes are baked with it (clashing names get the node
  // index appended), so the share must name its files as the whole bake does.
  const std::vector<bake::ObjectPlan> replanned = bake::planBake(scene, options);
  for (size_t i = 0; i < replanned.size(); ++i)
    if (replanned[i].stem != share[i].stem)
      throw Error("--shard: node '" + share[i].name + "' would be written as " + replanned[i].stem +
                  " instead of " + share[i].stem +
                  " (its name clashes with another node's); rename one of them");
  if (withDecals) {
    const std::vector<bake::DecalPlan> replannedDecals = bake::planDecals(scene, options);
    for (size_t i = 0; i < replannedDecals.size(); ++i)
      if (replannedDecals[i].stem != decals[i].stem)
        throw Error("--shard: node '" + decals[i].name + "' would be written as " +
                    replannedDecals[i].stem + " instead of " + decals[i].stem +
                    " (its name clashes with another node's); rename one of them");
  }
  return bake::bakeScene(scene, options, {{"shard", shardInfo}});
}

}  // namespace aof::server
