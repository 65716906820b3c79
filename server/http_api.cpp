#include "server/http_api.h"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>

#include "base/manifest.h"
#include "server/request_error.h"

namespace aof::server {

using nlohmann::json;

namespace {

void sendJson(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(jsonReplyBody(body), "application/json");
}

void sendError(httplib::Response& res, int status, const std::string& message) {
  if (status == 429 || status == 503) res.set_header("Retry-After", "1");
  if (status == 401) res.set_header("WWW-Authenticate", "Bearer realm=\"aofield\"");
  sendJson(res, status, {{"error", message}});
}

const char* kUnauthorized =
    "missing or wrong bearer token (send Authorization: Bearer <token from --token-file>)";

// A refused request's body is read and dropped so that a client still sending it gets the
// answer rather than a reset, but only so far: an unauthenticated client must not hold a
// thread or the server's memory.  The connection is closed after the answer.
constexpr size_t kRefusalDrainBytes = size_t{16} << 20;
constexpr auto kRefusalDrainTime = std::chrono::seconds(5);

constexpr size_t kMaxJsonBody = size_t{1} << 20;

void drainRefused(const httplib::Request& req, const httplib::ContentReader& reader) {
  size_t seen = 0;
  const auto deadline = std::chrono::steady_clock::now() + kRefusalDrainTime;
  auto more = [&](size_t n) {
    seen += n;
    return seen <= kRefusalDrainBytes && std::chrono::steady_clock::now() < deadline;
  };
  if (req.is_multipart_form_data())
    reader([&](const httplib::MultipartFormData&) { return more(0); },
           [&](const char*, size_t n) { return more(n); });
  else
    reader([&](const char*, size_t n) { return more(n); });
}

void refuse(httplib::Response& res, int status, const std::string& message) {
  sendError(res, status, message);
  res.set_header("Connection", "close");
}

// Whether the request carries a body (a length other than 0, or chunks).
bool hasBody(const httplib::Request& req) {
  if (req.has_header("Transfer-Encoding")) return true;
  const std::string length = req.get_header_value("Content-Length");
  return !length.empty() && length.find_first_not_of('0') != std::string::npos;
}

// Holds one of the --max-uploads slots while an upload is read.
class UploadSlot {
 public:
  UploadSlot(std::atomic<int>& inFlight, int max) : inFlight_(inFlight) {
    int n = inFlight_.load();
    while (n < max && !inFlight_.compare_exchange_weak(n, n + 1)) {
    }
    held_ = n < max;
  }
  ~UploadSlot() {
    if (held_) --inFlight_;
  }
  UploadSlot(const UploadSlot&) = delete;
  UploadSlot& operator=(const UploadSlot&) = delete;
  explicit operator bool() const { return held_; }

 private:
  std::atomic<int>& inFlight_;
  bool held_ = false;
};

void postBake(ApiContext& ctx, const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& reader) {
  auto drain = [&] { drainRefused(req, reader); };
  if (ctx.token && !ctx.token->allows(req.get_header_value("Authorization"))) {
    drain();
    return refuse(res, 401, kUnauthorized);
  }
  const std::string type = mediaType(req.get_header_value("Content-Type"));
  const std::optional<BodyKind> kind = bodyKindOf(type);
  const bool upload = kind == BodyKind::Glb;
  if (!kind) {
    drain();
    return refuse(res, 415,
                  "Content-Type must be application/json (a scene under the server's --root) or "
                  "model/gltf-binary (an uploaded GLB), not '" +
                      type + "'");
  }
  std::optional<UploadSlot> slot;
  if (upload) slot.emplace(ctx.uploadsInFlight, ctx.limits.maxUploads);
  if (slot && !*slot) {
    drain();
    return refuse(res, 429,
                  "too many uploads at once (--max-uploads " +
                      std::to_string(ctx.limits.maxUploads) + "); retry later");
  }
  // A JSON request names its scene: it needs no more than kMaxJsonBody, whatever --max-body
  // allows an upload (its parse costs many times its size).
  const size_t limit =
      upload ? ctx.limits.maxBodyBytes : std::min(ctx.limits.maxBodyBytes, kMaxJsonBody);
  // A declared length over the limit is refused before anything is read (httplib would
  // otherwise read it all to skip it).
  const std::string declared = req.get_header_value("Content-Length");
  bool tooLarge = false;
  if (!declared.empty()) {
    try {
      tooLarge = std::stoull(declared) > limit;
    } catch (const std::exception&) {
      tooLarge = true;  // more digits than 64 bits hold
    }
  }
  if (tooLarge) drain();
  std::string body;
  size_t dropped = 0;
  const auto start = std::chrono::steady_clock::now();
  const bool read = tooLarge || reader([&](const char* data, size_t n) {
                      if (body.size() + n > limit) tooLarge = true;
                      if (!tooLarge) {
                        body.append(data, n);
                        return true;
                      }
                      dropped += n;  // then drained as a refusal is
                      return dropped <= kRefusalDrainBytes &&
                             std::chrono::steady_clock::now() - start < kRefusalDrainTime;
                    });
  if (tooLarge || (!read && res.status == 413))
    return refuse(res, 413,
                  limit == ctx.limits.maxBodyBytes
                      ? "the request body is larger than this server's limit of " +
                            std::to_string(limit) + " bytes (--max-body)"
                      : "a JSON request is at most " + std::to_string(limit) +
                            " bytes (upload a GLB for a larger scene)");
  if (!read) return sendError(res, 400, "the request body could not be read");
  try {
    const std::multimap<std::string, std::string> query(req.params.begin(), req.params.end());
    const Submission sub = parseSubmission(*kind, query, body);
    const Scheduler::Submitted s = upload ? ctx.scheduler.submit(sub.request, sub.input, body)
                                          : ctx.scheduler.submit(sub.request, sub.input);
    res.set_header("Location", "/v1/bakes/" + s.job["id"].get<std::string>());
    sendJson(res, s.finished ? 200 : 202, s.job);
  } catch (const RequestError& e) {
    sendError(res, e.status(), e.what());
  }
}

template <class F>
httplib::Server::Handler guarded(F f) {
  return [f](const httplib::Request& req, httplib::Response& res) {
    try {
      f(req, res);
    } catch (const RequestError& e) {
      sendError(res, e.status(), e.what());
    }
  };
}

}  // namespace

std::string jsonReplyBody(const json& body) {
  return body.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

void installRoutes(httplib::Server& server, ApiContext& ctx) {
  // The limits are the handlers' own (postBake; any other body is refused before it is read):
  // httplib's would read an over-long body to its end to skip it, however slowly it came.
  server.set_payload_max_length(std::numeric_limits<size_t>::max());

  server.set_pre_routing_handler([&ctx](const httplib::Request& req, httplib::Response& res) {
    // A submission checks the token itself, while it reads the body (see postBake).  Every
    // other request is answered here before httplib reads a body it would buffer whole: only
    // a submission takes one.
    const bool submission = req.method == "POST" && req.path == "/v1/bakes";
    if (submission) return httplib::Server::HandlerResponse::Unhandled;
    const bool allowed = !ctx.token || req.path == "/v1/health" ||
                         ctx.token->allows(req.get_header_value("Authorization"));
    if (!allowed) {
      refuse(res, 401, kUnauthorized);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.method == "POST") {
      refuse(res, 404, "no such endpoint: POST " + req.path + " (submit bakes to POST /v1/bakes)");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (hasBody(req)) {
      refuse(res, 400, req.method + " " + req.path + " takes no request body");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  server.Post("/v1/bakes",
              [&ctx](const httplib::Request& req, httplib::Response& res,
                     const httplib::ContentReader& reader) { postBake(ctx, req, res, reader); });

  server.Get("/v1/bakes", guarded([&ctx](const httplib::Request& req, httplib::Response& res) {
               for (const auto& [key, value] : req.params)
                 if (key != "limit")
                   throw RequestError(
                       400, "unknown query parameter '" + key + "' (GET /v1/bakes takes limit)");
               size_t limit = 100;
               if (req.has_param("limit")) {
                 // Digits only; more than 10000 (however many digits) lists 10000.
                 const std::string text = req.get_param_value("limit");
                 const size_t first = text.find_first_not_of('0');
                 const bool digits =
                     !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
                 if (!digits || first == std::string::npos)
                   throw RequestError(400,
                                      "'limit' must be a positive integer, not '" + text + "'");
                 limit = text.size() - first > 5 ? 10000 : std::stoul(text.substr(first));
               }
               sendJson(res, 200, ctx.scheduler.list(std::min<size_t>(limit, 10000)));
             }));

  server.Get(kJobRoute, guarded([&ctx](const httplib::Request& req, httplib::Response& res) {
               sendJson(res, 200, ctx.scheduler.describe(req.matches[1]));
             }));

  server.Delete(kJobRoute, guarded([&ctx](const httplib::Request& req, httplib::Response& res) {
                  sendJson(res, 200, ctx.scheduler.cancel(req.matches[1]));
                }));

  server.Get(kJobFileRoute, guarded([&ctx](const httplib::Request& req, httplib::Response& res) {
               Scheduler::File f = ctx.scheduler.file(req.matches[1], req.matches[2]);
               res.set_header("ETag", "\"" + f.sha256 + "\"");
               if (!f.stream) return res.set_content(std::move(f.bytes), f.contentType.c_str());
               // Streamed in pieces: a field can be hundreds of MB, and many are fetched at once.
               res.set_content_provider(
                   static_cast<size_t>(f.size), f.contentType,
                   [stream = f.stream](size_t offset, size_t length, httplib::DataSink& sink) {
                     std::vector<char> piece(std::min<size_t>(length, size_t{1} << 20));
                     stream->seekg(static_cast<std::streamoff>(offset));
                     stream->read(piece.data(), static_cast<std::streamsize>(piece.size()));
                     const size_t n = static_cast<size_t>(stream->gcount());
                     return n > 0 && sink.write(piece.data(), n);
                   });
             }));

  server.Get("/v1/health", guarded([&ctx](const httplib::Request&, httplib::Response& res) {
               const Gauges g = ctx.scheduler.gauges();
               sendJson(res, 200,
                        {{"status", "ok"},
                         {"version", toolVersion()},
                         {"workers", g.workers},
                         {"busy_workers", g.busyWorkers},
                         {"gl", ctx.scheduler.glDescription()},
                         {"queue_depth", g.queueDepth},
                         {"jobs", g.jobsByState},
                         {"cache_entries", g.cacheEntries},
                         {"max_body", ctx.limits.maxBodyBytes}});
             }));

  server.Get("/metrics", guarded([&ctx](const httplib::Request&, httplib::Response& res) {
               Gauges g = ctx.scheduler.gauges();
               g.uploadsInFlight = ctx.uploadsInFlight.load();
               res.set_content(ctx.metrics.render(g), "text/plain; version=0.0.4; charset=utf-8");
             }));

  server.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        std::string message;
        switch (res.status) {
          case 404:
            message = "no such endpoint: " + req.method + " " + req.path;
            break;
          case 413:
            message = "the request body is larger than this server's limit (--max-body)";
            break;
          case 414:
            message = "the request URI is too long";
            break;
          case 400:
            message = "malformed HTTP request";
            break;
          default:
            message = "HTTP status " + std::to_string(res.status);
        }
        sendError(res, res.status, message);
        return httplib::Server::HandlerResponse::Handled;
      }));

  server.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        sendError(res, 500, "internal error: " + what);
      });

  server.set_logger([&ctx](const httplib::Request&, const httplib::Response& res) {
    ctx.metrics.countResponse(res.status);
  });
}

}  // namespace aof::server
