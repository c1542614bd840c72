#include "dome/datasets/progress.h"

#include <cstdio>
#include <unistd.h>

namespace dome {

ProgressBar::ProgressBar(std::string label, size_t total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet) {
  start_ = lastDraw_ = std::chrono::steady_clock::now();
}

ProgressBar::~ProgressBar() { finish(); }

double ProgressBar::elapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressBar::advance(size_t n) {
  done_ += n;
  if (quiet_) return;
  auto now = std::chrono::steady_clock::now();
  // Cheap check without the lock; redraw at most every 100 ms.
  if (std::chrono::duration<double>(now - lastDraw_).count() < 0.1) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (std::chrono::duration<double>(now - lastDraw_).count() < 0.1 || finished_) return;
  lastDraw_ = now;
  draw(false);
}

void ProgressBar::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  // Short jobs (under a second) print nothing at all.
  if (!quiet_ && (drawn_ || elapsedSeconds() > 1.0)) {
    draw(true);
    std::fputc('\n', stderr);
  }
}

static std::string formatSeconds(double s) {
  char buffer[32];
  if (s < 0 || s > 1e7) return "--:--";
  int total = int(s + 0.5);
  if (total >= 3600)
    std::snprintf(buffer, sizeof buffer, "%d:%02d:%02d", total / 3600, total / 60 % 60, total % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%02d:%02d", total / 60, total % 60);
  return buffer;
}

void ProgressBar::draw(bool final) {
  double elapsed = elapsedSeconds();
  if (!final && elapsed < 1.0) return;  // work under a second shows no bar
  size_t done = done_.load();
  double fraction = total_ ? std::min(1.0, double(done) / double(total_)) : 1.0;
  double rate = elapsed > 0 ? done / elapsed : 0;
  double eta = rate > 0 ? (double(total_) - double(done)) / rate : -1;
  const int width = 30;
  int filled = int(fraction * width);
  std::string bar(size_t(filled), '#');
  bar.resize(width, '.');
  bool tty = isatty(fileno(stderr));
  std::fprintf(stderr, "%s%s [%s] %3.0f%% %zu/%zu %.3g/s %s %s%s", tty ? "\r" : "", label_.c_str(),
               bar.c_str(), fraction * 100.0, done, total_, rate, final ? "in" : "ETA",
               formatSeconds(final ? elapsed : eta).c_str(), tty ? "\033[K" : "\n");
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace dome
