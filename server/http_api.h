// The HTTP API under /v1 (docs/server.md) on a cpp-httplib server: routes, bearer-token
// checks, the request limits, and JSON errors ({"error": "..."}) for every refusal.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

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

// The routes that take a job id and an output file name (matched against the decoded path).
inline constexpr const char* kJobRoute = R"(/v1/bakes/([^/]+))";
inline constexpr const char* kJobFileRoute = R"(/v1/bakes/([^/]+)/files/([^/]+))";

// Every reply's JSON text.  Request paths and query strings are not always UTF-8, and an
// error message may quote them: invalid bytes become U+FFFD instead of failing the reply.
std::string jsonReplyBody(const nlohmann::json& body);

}  // namespace aof::server
