#include "server/bake_server.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <httplib.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "base/error.h"
#include "server/auth.h"
#include "server/field_cache.h"
#include "server/http_api.h"
#include "server/job_input.h"
#include "server/metrics.h"
#include "server/scheduler.h"

namespace aof::server {
namespace fs = std::filesystem;

namespace {

// An exclusive lock on DATA/lock for the server's life: two servers on one journal would
// corrupt each other's records.  The kernel drops it when the process dies, even by kill -9.
class DataLock {
 public:
  explicit DataLock(const fs::path& dir) {
    const fs::path file = dir / "lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error(file.string() + ": cannot open (" + std::strerror(errno) + ")");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char buf[32] = {};
      const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      ::close(fd_);
      std::string pid(buf, n > 0 ? static_cast<size_t>(n) : 0);
      pid = pid.substr(0, pid.find('\n'));
      throw Error("--data " + dir.string() + " is in use by another aofield serve" +
                  (pid.empty() ? std::string() : " (pid " + pid + ")"));
    }
    const std::string me = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) < 0) {
      // the pid is only a courtesy for the message above
    }
  }
  ~DataLock() { ::close(fd_); }
  DataLock(const DataLock&) = delete;
  DataLock& operator=(const DataLock&) = delete;

 private:
  int fd_ = -1;
};

// httplib's thread pool, plus a look at the stop request whenever the listener is idle: a
// stop() that came before listening began is otherwise lost.
class RequestThreads : public httplib::TaskQueue {
 public:
  RequestThreads(size_t threads, std::function<void()> onIdle)
      : pool_(threads), onIdle_(std::move(onIdle)) {}
  void enqueue(std::function<void()> fn) override { pool_.enqueue(std::move(fn)); }
  void shutdown() override { pool_.shutdown(); }
  void on_idle() override { onIdle_(); }

 private:
  httplib::ThreadPool pool_;
  std::function<void()> onIdle_;
};

Log makeLog(bool quiet) {
  return [quiet](const std::string& line) {
    if (quiet) return;
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    ::gmtime_r(&t, &tm);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &tm);
    std::fprintf(stderr, "%s aofield serve: %s\n", stamp, line.c_str());
  };
}

fs::path preparedDataDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw Error("--data " + dir.string() + ": cannot create the directory");
  return fs::canonical(dir);
}

}  // namespace

struct BakeServer::Parts {
  explicit Parts(const ServeOptions& o)
      : log(makeLog(o.quiet)),
        data(preparedDataDir(o.data)),
        lock(data),
        inputs(o.root ? std::optional<SceneRoot>(SceneRoot(*o.root)) : std::nullopt,
               data / "uploads"),
        cache(data / "cache"),
        scheduler(SchedulerConfig{data / "journal.jsonl", o.workers, o.backend, o.maxQueue,
                                  o.maxJobVoxels, o.maxJobObjects, o.keepJobs},
                  inputs, cache, metrics, log),
        api{scheduler, metrics, nullptr, ApiLimits{o.maxBodyBytes, o.maxUploads}} {}

  Log log;
  fs::path data;
  DataLock lock;
  Metrics metrics;
  JobInputs inputs;
  FieldCache cache;
  Scheduler scheduler;
  std::optional<TokenCheck> token;
  ApiContext api;
  httplib::Server http;
  int listenSocket = -1;  // owned by `http`
  std::atomic<bool> stopRequested{false};
  std::string url;
};

BakeServer::BakeServer(const ServeOptions& o) {
  if (!o.listen.loopback && !o.tokenFile)
    throw Error(
        "--listen " + o.listen.host + ":" + std::to_string(o.listen.port) +
        " is reachable from other machines; that needs --token-file FILE (clients then send "
        "Authorization: Bearer <token>)");
  if (o.workers < 1 || o.workers > 64) throw Error("--workers must be between 1 and 64");
  if (o.httpThreads < 1 || o.httpThreads > 1024)
    throw Error("--http-threads must be between 1 and 1024");
  if (o.maxUploads < 1) throw Error("--max-uploads must be at least 1");
  if (o.maxQueue < 1) throw Error("--max-queue must be at least 1");
  if (o.keepJobs < 1)
    throw Error("--keep-jobs must be at least 1 (a job is answered as it finishes)");
  if (o.maxJobVoxels < 1 || o.maxJobObjects < 1)
    throw Error("--max-job-voxels and --max-job-objects must be at least 1");
  std::optional<std::string> token;
  if (o.tokenFile) token = readTokenFile(*o.tokenFile);
  parts_ = std::make_unique<Parts>(o);
  Parts& p = *parts_;
  if (token) {
    p.token.emplace(*token);
    p.api.token = &*p.token;
  }
  const int threads = o.httpThreads;
  p.http.new_task_queue = [threads, &p] {
    return new RequestThreads(static_cast<size_t>(threads), [&p] {
      if (p.stopRequested) p.http.stop();
    });
  };
  p.http.set_idle_interval(0, 100 * 1000);
  // SO_REUSEADDR only: httplib's default SO_REUSEPORT would let a second server share the port.
  p.http.set_socket_options([&p](int sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    p.listenSocket = sock;
  });
  p.http.set_read_timeout(15, 0);
  p.http.set_write_timeout(30, 0);
  // One request per connection.  httplib (0.11) keeps a connection open whatever
  // Connection header the answer carries, so after a refusal whose body was not read whole
  // the rest of that body would be parsed as the next request, a byte at a time, holding the
  // thread; closing after every answer is what the refusals need, and costs a loopback
  // client a connect per request.
  p.http.set_keep_alive_max_count(1);
  installRoutes(p.http, p.api);
  int port = o.listen.port;
  if (port == 0) {
    port = p.http.bind_to_any_port(o.listen.host);
    if (port < 0) throw Error("--listen " + o.listen.host + ":0: cannot bind");
  } else if (!p.http.bind_to_port(o.listen.host, port)) {
    throw Error("--listen " + o.listen.host + ":" + std::to_string(port) +
                ": cannot bind (in use?)");
  }
  // httplib listens with a backlog of 5, so a burst of clients would meet resets and 1 s SYN
  // retries; listening again on the bound socket raises it.
  if (p.listenSocket >= 0) ::listen(p.listenSocket, SOMAXCONN);
  p.url = o.listen.url(port);
  p.log("listening on " + p.url + " with " + std::to_string(p.scheduler.workers()) +
        " worker(s), " + p.scheduler.glDescription() + "; data in " + p.data.string() +
        (o.root ? "; scenes under " + fs::canonical(*o.root).string()
                : "; uploads only (no --root)") +
        (token ? "; bearer token required" : ""));
}

BakeServer::~BakeServer() {
  if (parts_) parts_->scheduler.stop();
}

const std::string& BakeServer::url() const {
  return parts_->url;
}
const std::string& BakeServer::glDescription() const {
  return parts_->scheduler.glDescription();
}

void BakeServer::run() {
  const bool served = parts_->stopRequested || parts_->http.listen_after_bind();
  parts_->scheduler.stop();
  if (!served && !parts_->stopRequested)
    throw Error(parts_->url + ": the HTTP server stopped unexpectedly");
}

void BakeServer::stop() {
  parts_->stopRequested = true;
  parts_->http.stop();
}

}  // namespace aof::server
