// `aofield serve` put together: the data directory (locked against a second server), the
// field cache, the scheduler with its GL workers, and the HTTP API on the listening socket.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "gl/context.h"
#include "server/listen_address.h"

namespace aof::server {

struct ServeOptions {
  ListenAddress listen;
  std::filesystem::path data = "aofield-data";
  std::optional<std::filesystem::path> root;
  std::optional<std::filesystem::path> tokenFile;
  gl::Backend backend = gl::Backend::Auto;
  int workers = 1;
  int httpThreads = 32;
  size_t maxBodyBytes = size_t{256} << 20;
  size_t maxJobVoxels = size_t{1} << 26;
  size_t maxJobObjects = 1024;
  size_t maxQueue = 1000;
  int maxUploads = 4;
  size_t keepJobs = 10000;
  bool quiet = false;
};

class BakeServer {
 public:
  // Refuses (aof::Error) a non-loopback address without a token, a data directory another
  // server holds, GL that cannot be started, and a port that cannot be bound.
  explicit BakeServer(const ServeOptions& options);
  ~BakeServer();
  BakeServer(const BakeServer&) = delete;
  BakeServer& operator=(const BakeServer&) = delete;

  const std::string& url() const;
  const std::string& glDescription() const;
  void run();   // serves until stop()
  void stop();  // from any thread, also before run() has begun

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
};

}  // namespace aof::server
