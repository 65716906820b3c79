// `aofield bake --server URL`: the client.  Each planned object goes to the server as a
// small GLB of its object-space geometry with the planned settings, so the server computes
// the same bake key (checked) and its cache serves the object whichever scene it came from.
// The client polls the jobs, downloads each file, checks its SHA-256, and returns the files
// and manifest entries a local bake would write.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bake_gl/bake_scene.h"

namespace aof::server {

struct RemoteOptions {
  std::string url;  // http://HOST:PORT or https://HOST:PORT, optionally with a path prefix
  std::optional<std::string> token;  // sent as Authorization: Bearer
  bool progressBar = false;
};

struct RemoteBake {
  std::vector<ManifestEntry> entries;        // in plan order, named after the local stems
  std::map<std::string, std::string> files;  // file name -> verified bytes
  std::string glDescription;                 // the server's GL context
  size_t voxels = 0;
  size_t fromCache = 0;  // objects the server did not bake for this client
};

// Throws aof::Error naming the server and the object when anything fails; on SIGINT or
// SIGTERM the submitted jobs are cancelled first.
RemoteBake bakeRemotely(const Scene& scene, const std::vector<bake::ObjectPlan>& plans,
                        const bake::BakeOptions& options, const RemoteOptions& remote);

}  // namespace aof::server
