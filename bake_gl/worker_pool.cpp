#include "bake_gl/worker_pool.h"

#include "base/error.h"

namespace aof::bake {

GlWorkerPool::GlWorkerPool(gl::Backend backend, int workers) {
  if (workers < 1) throw Error("--threads must be at least 1");
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this, backend, i] { loop(backend, i); });
  std::unique_lock lock(mutex_);
  done_.wait(lock, [&] { return started_ == workers; });
  if (error_) {
    stop_ = true;
    wake_.notify_all();
    lock.unlock();
    for (auto& t : threads_) t.join();
    threads_.clear();
    std::rethrow_exception(error_);
  }
}

GlWorkerPool::~GlWorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

void GlWorkerPool::run(const Task& task) {
  std::unique_lock lock(mutex_);
  task_ = &task;
  error_ = nullptr;
  pending_ = size();
  ++generation_;
  wake_.notify_all();
  done_.wait(lock, [&] { return pending_ == 0; });
  task_ = nullptr;
  if (error_) std::rethrow_exception(error_);
}

void GlWorkerPool::loop(gl::Backend backend, int index) {
  std::unique_ptr<gl::Context> ctx;
  try {
    ctx = gl::createContext(backend);
  } catch (...) {
    std::lock_guard lock(mutex_);
    if (!error_) error_ = std::current_exception();
  }
  {
    std::lock_guard lock(mutex_);
    if (ctx && index == 0) {
      resolved_ = ctx->backend();
      description_ = ctx->description();
    }
    ++started_;
  }
  done_.notify_all();
  if (!ctx) return;
  unsigned long seen = 0;
  for (;;) {
    const Task* task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) break;
      seen = generation_;
      task = task_;
    }
    try {
      (*task)(*ctx, index);
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    {
      std::lock_guard lock(mutex_);
      --pending_;
    }
    done_.notify_all();
  }
  ctx.reset();
}

}  // namespace aof::bake
