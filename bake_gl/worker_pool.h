// Worker threads that each own a headless GL context for their whole life, so contexts are
// made once and stay warm across objects (and, in the server, across jobs).
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "gl/context.h"

namespace aof::bake {

class GlWorkerPool {
 public:
  using Task = std::function<void(gl::Context& ctx, int worker)>;

  // Starts `workers` threads and creates their contexts; throws aof::Error if one fails.
  GlWorkerPool(gl::Backend backend, int workers);
  ~GlWorkerPool();
  GlWorkerPool(const GlWorkerPool&) = delete;
  GlWorkerPool& operator=(const GlWorkerPool&) = delete;

  int size() const { return static_cast<int>(threads_.size()); }
  gl::Backend backend() const { return resolved_; }
  const std::string& description() const { return description_; }
  // Runs `task` on every worker at once and waits; rethrows the first exception raised.
  void run(const Task& task);

 private:
  void loop(gl::Backend backend, int index);

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const Task* task_ = nullptr;
  unsigned long generation_ = 0;
  int pending_ = 0;
  int started_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  gl::Backend resolved_ = gl::Backend::Egl;
  std::string description_;
};

}  // namespace aof::bake
