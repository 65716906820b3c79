// `aofield serve`: the headless bake server (docs/server.md).
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <thread>

#include "base/error.h"
#include "cmd/commands.h"
#include "server/bake_server.h"

namespace aof::cmd {

namespace {

struct ServeArgs {
  std::string listen = "127.0.0.1:8765";
  std::string data = "aofield-data";
  std::string root;
  std::string tokenFile;
  std::string gl = "auto";
  int workers = 1;
  int httpThreads = 32;
  std::string maxBody = "256M";
  size_t maxJobVoxels = size_t{1} << 26;
  size_t maxJobObjects = 1024;
  size_t maxQueue = 1000;
  int maxUploads = 4;
  size_t keepJobs = 10000;
  bool quiet = false;
};

size_t parseByteSize(const std::string& text, const std::string& flag) {
  size_t used = 0;
  unsigned long long v = 0;
  try {
    v = std::stoull(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const std::string suffix = used ? text.substr(used) : "";
  int shift = -1;
  if (suffix.empty() || suffix == "B")
    shift = 0;
  else if (suffix == "K" || suffix == "KiB")
    shift = 10;
  else if (suffix == "M" || suffix == "MiB")
    shift = 20;
  else if (suffix == "G" || suffix == "GiB")
    shift = 30;
  if (!used || shift < 0 || v == 0 || v > (~0ULL >> (shift + 1)))
    throw Error(flag + " '" + text + "': expected a size in bytes such as 65536, 512K, 64M or 1G");
  return static_cast<size_t>(v << shift);
}

// SIGINT and SIGTERM are taken by one thread (sigtimedwait) instead of a handler, so shutting
// down needs no global state; SIGPIPE stays blocked so that a vanished client is a write error.
class SignalWatch {
 public:
  explicit SignalWatch(server::BakeServer& server) {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    thread_ = std::thread([this, &server] {
      const timespec tick{0, 200 * 1000 * 1000};
      while (!done_) {
        const int sig = ::sigtimedwait(&set_, nullptr, &tick);
        if (sig == SIGINT || sig == SIGTERM) {
          std::fprintf(stderr,
                       "aofield serve: %s: stopping (unfinished jobs resume on the next start)\n",
                       sig == SIGINT ? "SIGINT" : "SIGTERM");
          server.stop();
          return;
        }
      }
    });
  }
  ~SignalWatch() {
    done_ = true;
    thread_.join();
  }
  SignalWatch(const SignalWatch&) = delete;
  SignalWatch& operator=(const SignalWatch&) = delete;

 private:
  sigset_t set_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

class BlockedSignals {
 public:
  BlockedSignals() {
    sigset_t set;
    sigemptyset(&set);
    for (int s : {SIGINT, SIGTERM, SIGPIPE}) sigaddset(&set, s);
    ::pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~BlockedSignals() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  BlockedSignals(const BlockedSignals&) = delete;
  BlockedSignals& operator=(const BlockedSignals&) = delete;

 private:
  sigset_t old_;
};

}  // namespace

Action addServeCommand(CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  CLI::App* c = app.add_subcommand(
      "serve", "Run the headless bake server (HTTP JSON API, cache, journal; docs/server.md)");
  c->add_option(
       "--listen", a->listen,
       "HOST:PORT to listen on (numeric; port 0 picks a free one); an address other than loopback "
       "needs --token-file")
      ->capture_default_str();
  c->add_option("--data", a->data, "Directory for the journal, the field cache and uploads")
      ->capture_default_str();
  c->add_option("--root", a->root,
                "Directory whose scenes may be baked by path (without it: uploads only)");
  c->add_option("--token-file", a->tokenFile, "File holding the bearer token clients must send");
  c->add_option("--gl", a->gl, "GL backend: auto, egl or osmesa")->capture_default_str();
  c->add_option("--workers", a->workers, "Worker threads, each with its own GL context")
      ->capture_default_str();
  c->add_option("--http-threads", a->httpThreads, "Threads answering HTTP requests")
      ->capture_default_str();
  c->add_option("--max-body", a->maxBody, "Largest request body (bytes; K, M, G suffixes)")
      ->capture_default_str();
  c->add_option("--max-job-voxels", a->maxJobVoxels, "Most voxels one job may ask for")
      ->capture_default_str();
  c->add_option("--max-job-objects", a->maxJobObjects, "Most objects one job may ask for")
      ->capture_default_str();
  c->add_option("--max-queue", a->maxQueue, "Most jobs queued or running at once")
      ->capture_default_str();
  c->add_option("--max-uploads", a->maxUploads, "Most GLB uploads received at once")
      ->capture_default_str();
  c->add_option("--keep-jobs", a->keepJobs, "Finished jobs remembered (older ones are forgotten)")
      ->capture_default_str();
  c->add_flag("--quiet", a->quiet, "No log lines on stderr");
  return [a]() {
    server::ServeOptions o;
    o.listen = server::parseListenAddress(a->listen);
    o.data = a->data;
    if (!a->root.empty()) o.root = a->root;
    if (!a->tokenFile.empty()) o.tokenFile = a->tokenFile;
    auto backend = gl::parseBackend(a->gl);
    if (!backend) throw Error("--gl '" + a->gl + "': expected auto, egl or osmesa");
    o.backend = *backend;
    o.workers = a->workers;
    o.httpThreads = a->httpThreads;
    o.maxBodyBytes = parseByteSize(a->maxBody, "--max-body");
    o.maxJobVoxels = a->maxJobVoxels;
    o.maxJobObjects = a->maxJobObjects;
    o.maxQueue = a->maxQueue;
    o.maxUploads = a->maxUploads;
    o.keepJobs = a->keepJobs;
    o.quiet = a->quiet;

    BlockedSignals blocked;  // before any thread starts, so that every thread inherits the mask
    server::BakeServer server(o);
    std::printf("aofield serve: listening on %s\n", server.url().c_str());
    std::fflush(stdout);
    {
      SignalWatch watch(server);
      server.run();
    }
    return 0;
  };
}

}  // namespace aof::cmd
