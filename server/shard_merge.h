// `aofield bake --merge DIR... -o OUT`: joins the directories of one sharded bake into the
// output the unsharded bake would have written.  It refuses a set that is not exactly one
// complete set of shards of the same bake, and any file that does not match its SHA-256.
#pragma once

#include <filesystem>
#include <vector>

namespace aof::server {

struct MergeSummary {
  size_t shards = 0;
  size_t objects = 0;
  size_t files = 0;
};

MergeSummary mergeShards(const std::vector<std::filesystem::path>& shardDirs,
                         const std::filesystem::path& out);

}  // namespace aof::server
