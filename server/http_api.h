// The HTTP API under /v1 (docs/server.md) on a cpp-httplib server: routes, bearer-token
// checks, the request limits, and JSON errors ({"error": "..."}) for every refusal.
#pragma once

#include <atomic>
#include <cstddef>

#include "server/auth.h"
#include "server/metrics.h"
#include "server/scheduler.h"

namespace httplib {
class Server;
}

namespace aof::server {

struct ApiLimits {
  size_t maxBodyBytes = size_t{256} << 20;
  int maxUploads = 4;  // GLB uploads received at once
};

struct ApiContext {
  Scheduler& scheduler;
  Metrics& metrics;
  const TokenCheck* token =
      nullptr;  // null: no Authorization needed (loopback without --token-file)
  ApiLimits limits;
  std::atomic<int> uploadsInFlight{0};
};

void installRoutes(httplib::Server& server, ApiContext& context);

}  // namespace aof::server
