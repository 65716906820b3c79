#include "bake_gl/progress.h"

#include <unistd.h>

#include <cstdio>

namespace aof::bake {

bool stderrIsTerminal() {
  return ::isatty(STDERR_FILENO) == 1;
}

ProgressBar::ProgressBar(size_t total, bool enabled, std::string unit)
    : total_(total),
      enabled_(enabled),
      unit_(std::move(unit)),
      start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::add(size_t n) {
  done_ += n;
  draw(false);
}

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  draw(true);
  std::fputc('\n', stderr);
}

void ProgressBar::draw(bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - lastDraw_ < std::chrono::milliseconds(100)) return;
  lastDraw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double fraction = total_ ? static_cast<double>(done_) / total_ : 1.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  char eta[32] = "--";
  if (done_ > 0 && done_ < total_)
    std::snprintf(eta, sizeof eta, "%.0fs", elapsed / done_ * (total_ - done_));
  else if (done_ >= total_)
    std::snprintf(eta, sizeof eta, "done in %.1fs", elapsed);
  std::fprintf(stderr, "\r[%s%s] %zu/%zu %s  ETA %s   ", std::string(filled, '#').c_str(),
               std::string(kWidth - filled, ' ').c_str(), done_, total_, unit_.c_str(), eta);
  std::fflush(stderr);
}

}  // namespace aof::bake
