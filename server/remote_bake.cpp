#include "server/remote_bake.h"

#include <pthread.h>
#include <signal.h>

#include <httplib.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <thread>

#include "bake_gl/progress.h"
#include "base/error.h"
#include "base/hash.h"
#include "server/object_glb.h"

namespace aof::server {

using nlohmann::json;

namespace {

std::string percentEncoded(const std::string& s) {
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

struct ServerUrl {
  std::string origin;  // scheme://host:port
  std::string prefix;  // "" or "/some/path"
};

ServerUrl parseServerUrl(const std::string& url) {
  const size_t scheme = url.find("://");
  if (scheme == std::string::npos ||
      (url.compare(0, scheme, "http") != 0 && url.compare(0, scheme, "https") != 0))
    throw Error("--server '" + url + "': expected http://HOST:PORT or https://HOST:PORT");
  const size_t slash = url.find('/', scheme + 3);
  ServerUrl u{url.substr(0, slash), slash == std::string::npos ? "" : url.substr(slash)};
  while (!u.prefix.empty() && u.prefix.back() == '/') u.prefix.pop_back();
  if (u.origin.size() <= scheme + 3) throw Error("--server '" + url + "': no host");
  return u;
}

// SIGINT and SIGTERM are held back while the client talks to the server and are collected
// while it waits between polls, so that an interrupted client can cancel its jobs.
class InterruptWatch {
 public:
  InterruptWatch() {
    sigemptyset(&wait_);
    sigaddset(&wait_, SIGINT);
    sigaddset(&wait_, SIGTERM);
    sigset_t block = wait_;
    sigaddset(&block, SIGPIPE);  // a dropped connection is an error, not the end of the process
    ::pthread_sigmask(SIG_BLOCK, &block, &old_);
  }
  // A SIGPIPE from a connection the server closed is still pending: taken first, or it
  // would end the process the moment the mask is restored (found in review).
  ~InterruptWatch() {
    sigset_t pipe;
    sigemptyset(&pipe);
    sigaddset(&pipe, SIGPIPE);
    const timespec now{0, 0};
    while (::sigtimedwait(&pipe, nullptr, &now) == SIGPIPE) {
    }
    ::pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  InterruptWatch(const InterruptWatch&) = delete;
  InterruptWatch& operator=(const InterruptWatch&) = delete;

  // Sleeps up to `d`; true when interrupted.
  bool sleep(std::chrono::milliseconds d) {
    const timespec t{static_cast<time_t>(d.count() / 1000),
                     static_cast<long>(d.count() % 1000) * 1000000L};
    const int sig = ::sigtimedwait(&wait_, nullptr, &t);
    return sig == SIGINT || sig == SIGTERM;
  }

 private:
  sigset_t wait_, old_;
};

struct Interrupted : Error {
  Interrupted() : Error("interrupted") {}
};

class Connection {
 public:
  Connection(const RemoteOptions& o, InterruptWatch& watch)
      : url_(parseServerUrl(o.url)), shown_(o.url), client_(url_.origin), watch_(watch) {
    if (!client_.is_valid()) throw Error("--server '" + o.url + "': cannot make a client for it");
    client_.set_keep_alive(true);
    client_.set_connection_timeout(10, 0);
    client_.set_read_timeout(120, 0);
    client_.set_write_timeout(120, 0);
    if (o.token) headers_.emplace("Authorization", "Bearer " + *o.token);
  }

  const std::string& shown() const { return shown_; }

  // Which answers send() waits out and asks again: "busy" ones (429 and 503), only 503 (a
  // submission handles a full queue itself), or none (a file's 503 means the server bakes it
  // again, which the caller waits for by polling its job).
  enum class Retry { Busy, Unavailable, None };

  // Sends a request, retrying connection failures and the `retry` answers a few times.
  httplib::Result send(const std::string& method, const std::string& path,
                       const std::string& body = {}, const std::string& contentType = {},
                       Retry retry = Retry::Busy) {
    constexpr int kBusyAttempts = 8, kUnreachableAttempts = 3;
    for (int attempt = 1;; ++attempt) {
      httplib::Result r = method == "GET" ? client_.Get(url_.prefix + path, headers_)
                          : method == "DELETE"
                              ? client_.Delete(url_.prefix + path, headers_)
                              : client_.Post(url_.prefix + path, headers_, body, contentType);
      const bool busy = r && ((r->status == 429 && retry == Retry::Busy) ||
                              (r->status == 503 && retry != Retry::None));
      if ((r && !busy) || attempt == (r ? kBusyAttempts : kUnreachableAttempts)) return r;
      double wait = std::min(4.0, 0.25 * (1 << std::min(attempt - 1, 4)));
      if (busy && r->has_header("Retry-After")) {
        try {
          wait = std::clamp(std::stod(r->get_header_value("Retry-After")), 0.1, 10.0);
        } catch (const std::exception&) {
        }
      }
      if (watch_.sleep(std::chrono::milliseconds(static_cast<int>(wait * 1000))))
        throw Interrupted();
    }
  }

  // The body of a 2xx answer; anything else becomes an aof::Error carrying the server's message.
  std::string expect(const httplib::Result& r, const std::string& what) {
    if (!r)
      throw Error(what + ": cannot reach the bake server at " + shown_ + " (" +
                  httplib::to_string(r.error()) + ")");
    if (r->status >= 200 && r->status < 300) return r->body;
    std::string message = r->body;
    const json j = json::parse(r->body, nullptr, false);
    if (!j.is_discarded() && j.is_object() && j.contains("error") && j["error"].is_string())
      message = j["error"].get<std::string>();
    throw Error(what + ": the bake server answered " + std::to_string(r->status) + ": " + message);
  }

  json expectJson(const httplib::Result& r, const std::string& what) {
    json j = json::parse(expect(r, what), nullptr, false);
    if (j.is_discarded() || !j.is_object())
      throw Error(what + ": the bake server at " + shown_ + " answered something that is not JSON");
    return j;
  }

 private:
  ServerUrl url_;
  std::string shown_;
  httplib::Client client_;
  httplib::Headers headers_;
  InterruptWatch& watch_;
};

std::string formatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

struct Submission {
  const bake::ObjectPlan* plan = nullptr;
  std::string id;
  json job;  // the latest description
};

bool finished(const json& job) {
  const std::string s = job.value("state", "");
  return s == "done" || s == "failed" || s == "cancelled";
}

}  // namespace

RemoteBake bakeRemotely(const Scene& scene, const std::vector<bake::ObjectPlan>& plans,
                        const bake::BakeOptions& options, const RemoteOptions& remote) {
  InterruptWatch watch;
  Connection server(remote, watch);
  std::vector<Submission> jobs;
  auto cancelAll = [&] {
    for (const Submission& s : jobs) {
      if (finished(s.job)) continue;
      try {
        server.send("DELETE", "/v1/bakes/" + s.id);
      } catch (const std::exception&) {
        // best effort: the client is giving up either way
      }
    }
  };
  try {
    // Jobs go in as the server's queue takes them: a 429 (--max-queue, shared with other
    // clients) waits while the jobs already in make room, not fail the bake.
    size_t submitted = 0;
    std::string lastRefusal;  // the server's last 429, for the message if it never relents
    // Between refused submissions the wait doubles, to 30 s: each try sends the upload again.
    std::chrono::milliseconds busyWait(1000);
    auto submitMore = [&] {  // true while plans are left that the queue would not take
      for (; submitted < plans.size(); ++submitted) {
        const bake::ObjectPlan& p = plans[submitted];
        const std::string what = scene.displayName() + ": node '" + p.name + "'";
        std::string path = "/v1/bakes?object=" + percentEncoded(p.name) +
                           "&res=" + std::to_string(p.res.x) + "," + std::to_string(p.res.y) + "," +
                           std::to_string(p.res.z) + "&cube=" + std::to_string(p.cube) +
                           "&padding=" + formatDouble(p.padding) +
                           "&boundary=" + std::string(toString(options.boundary)) +
                           "&method=" + std::string(bake::toString(options.method)) +
                           "&lod_error=" + formatDouble(options.lodErrorTexels) +
                           "&name=" + percentEncoded(scene.displayName() + "#" + p.name);
        const std::string upload = objectGlb(p);
        const httplib::Result r =
            server.send("POST", path, upload, "model/gltf-binary", Connection::Retry::Unavailable);
        if (r && r->status == 429) {
          lastRefusal = r->body;
          return true;
        }
        if (!r && (r.error() == httplib::Error::Write || r.error() == httplib::Error::Read)) {
          // The server answered and closed before taking the whole upload (a refusal drains
          // 16 MiB at most): requests without a body say whether that was its size or the
          // token; otherwise it was busy.
          const json health = server.expectJson(server.send("GET", "/v1/health"), what);
          if (health.contains("max_body") && health["max_body"].is_number_unsigned() &&
              upload.size() > health["max_body"].get<size_t>())
            throw Error(what + ": its upload of " + std::to_string(upload.size()) +
                        " bytes is larger than the bake server's --max-body of " +
                        std::to_string(health["max_body"].get<size_t>()));
          const httplib::Result probe = server.send("GET", "/v1/bakes?limit=1");
          if (!probe || probe->status == 401) server.expect(probe, what);
          lastRefusal = "the upload was cut short";
          return true;  // busy: wait, and send it again
        }
        json job = server.expectJson(r, what);
        busyWait = std::chrono::milliseconds(1000);
        const std::string key = bake::bakeKey(p, options);
        if (!job.contains("objects") || job["objects"].size() != 1 ||
            job["objects"][0].value("bake_key", "") != key)
          throw Error(what +
                      ": the bake server planned it differently (its bake key differs from this "
                      "client's; are both the same aofield version?)");
        jobs.push_back({&p, job.at("id").get<std::string>(), job});
        if (watch.sleep(std::chrono::milliseconds(0))) throw Interrupted();
      }
      return false;
    };

    size_t totalVoxels = 0;
    for (const bake::ObjectPlan& p : plans)
      totalVoxels += static_cast<size_t>(p.res.x) * p.res.y * p.res.z;
    bake::ProgressBar bar(totalVoxels, remote.progressBar);
    size_t shown = 0;
    constexpr auto kFullQueuePatience = std::chrono::minutes(10);
    auto lastProgress = std::chrono::steady_clock::now();
    auto poll = [&] {
      for (;;) {
        const bool queueFull = submitMore();
        size_t done = 0;
        bool all = true, inFlight = false;
        for (Submission& s : jobs) {
          if (!finished(s.job)) {
            s.job = server.expectJson(server.send("GET", "/v1/bakes/" + s.id),
                                      scene.displayName() + ": node '" + s.plan->name + "'");
            if (finished(s.job)) lastProgress = std::chrono::steady_clock::now();
          }
          done += s.job["progress"].value("voxels_done", size_t{0});
          all = all && finished(s.job);
          inFlight = inFlight || !finished(s.job);
          const std::string state = s.job.value("state", "");
          if (state == "failed" || state == "cancelled")
            throw Error(scene.displayName() + ": node '" + s.plan->name +
                        "': the bake server's job " + s.id + " " + state +
                        (s.job["error"].is_string() ? ": " + s.job["error"].get<std::string>()
                                                    : std::string()));
        }
        if (done > shown) {
          bar.add(done - shown);
          shown = done;
          lastProgress = std::chrono::steady_clock::now();
        }
        if (all && !queueFull) return;
        // Others' jobs fill the queue and none of ours is there to make room: give up after
        // a while rather than wait for ever.
        if (queueFull && !inFlight &&
            std::chrono::steady_clock::now() - lastProgress > kFullQueuePatience)
          throw Error(scene.displayName() + ": the bake server has refused new jobs for 10 " +
                      "minutes (" + lastRefusal + "); " + std::to_string(plans.size() - submitted) +
                      " object(s) were not taken");
        if (watch.sleep(queueFull ? busyWait : std::chrono::milliseconds(200))) throw Interrupted();
        if (queueFull) busyWait = std::min(2 * busyWait, std::chrono::milliseconds(30000));
      }
    };
    poll();
    bar.finish();

    RemoteBake out;
    for (Submission& s : jobs) {
      const bake::ObjectPlan& p = *s.plan;
      const std::string what = scene.displayName() + ": node '" + p.name + "'";
      for (int attempt = 1;; ++attempt) {
        const json& obj = s.job.at("objects").at(0);
        const std::string serverStem = obj.at("stem").get<std::string>();
        ManifestEntry e;
        e.kind = "field";
        e.node = p.name;
        e.nodeIndex = p.node;
        e.world = scene.nodes()[p.node].world;
        const json& field = obj.at("field");
        e.settings = field.at("settings");
        e.geometryHash = field.at("geometry_sha256").get<std::string>();
        e.triangles = field.at("triangles").get<size_t>();
        e.bakeSeconds = field.at("bake_seconds").get<double>();
        std::map<std::string, std::string> got;
        bool rebaking = false;
        for (const auto& [role, serverName] :
             obj.at("files").get<std::map<std::string, std::string>>()) {
          std::string sha;
          for (const json& f : s.job.at("files"))
            if (f.at("name") == serverName) sha = f.at("sha256").get<std::string>();
          const httplib::Result r =
              server.send("GET", "/v1/bakes/" + s.id + "/files/" + percentEncoded(serverName), {},
                          {}, Connection::Retry::None);
          if (r && r->status == 503 &&
              attempt < 3) {  // the server found its copy corrupt and bakes it again
            rebaking = true;
            break;
          }
          std::string bytes = server.expect(r, what + ": downloading " + serverName);
          if (sha.empty() || sha256Hex(std::as_bytes(std::span(bytes.data(), bytes.size()))) != sha)
            throw Error(what + ": " + serverName +
                        " from the bake server does not match its SHA-256");
          const std::string name = p.stem + serverName.substr(serverStem.size());
          e.files[role] = name;
          e.sha256[name] = sha;
          got[name] = std::move(bytes);
        }
        if (rebaking) {
          s.job["state"] = "queued";
          poll();
          continue;
        }
        if (e.settings.value("bake_key", "") != bake::bakeKey(p, options))
          throw Error(what + ": the bake server returned a field for another bake key");
        for (auto& [name, bytes] : got) out.files[name] = std::move(bytes);
        out.entries.push_back(std::move(e));
        out.voxels += static_cast<size_t>(p.res.x) * p.res.y * p.res.z;
        if (obj.value("source", "") != "baked") ++out.fromCache;
        out.glDescription = s.job.value("gl", "");
        break;
      }
    }
    return out;
  } catch (const Interrupted&) {
    cancelAll();
    throw Error("interrupted; the jobs submitted to " + server.shown() + " were cancelled");
  } catch (const std::exception&) {
    cancelAll();
    throw;
  }
}

}  // namespace aof::server
