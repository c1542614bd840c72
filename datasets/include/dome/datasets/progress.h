// A progress bar on stderr with rate and ETA, safe to advance from many
// threads; redraws at most ten times a second and never writes to stdout.
// Libraries take a ProgressBar* that may be null (no progress shown).
#pragma once
#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace dome {

class ProgressBar {
 public:
  ProgressBar(std::string label, size_t total, bool quiet = false);
  ~ProgressBar();  // finishes the line if it was drawn
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void advance(size_t n = 1);
  void finish();
  size_t done() const { return done_.load(); }
  double elapsedSeconds() const;

 private:
  void draw(bool final);
  std::string label_;
  size_t total_;
  bool quiet_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_, lastDraw_;
  std::mutex mutex_;
  bool drawn_ = false, finished_ = false;
};

// Null-safe helper for library code.
inline void advance(ProgressBar* bar, size_t n = 1) {
  if (bar) bar->advance(n);
}

}  // namespace dome
