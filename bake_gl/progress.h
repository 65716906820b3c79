// A one-line progress bar with ETA on stderr; silent when disabled (not a terminal, --quiet).
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace aof::bake {

class ProgressBar {
 public:
  ProgressBar(size_t total, bool enabled, std::string unit = "voxels");
  ~ProgressBar();
  void add(size_t n);  // not thread-safe: callers serialise
  void finish();

 private:
  void draw(bool force);
  size_t total_, done_ = 0;
  bool enabled_, finished_ = false;
  std::string unit_;
  std::chrono::steady_clock::time_point start_, lastDraw_;
};

bool stderrIsTerminal();

}  // namespace aof::bake
