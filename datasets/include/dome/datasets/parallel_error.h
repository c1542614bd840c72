// The first exception thrown inside an OpenMP loop, kept to rethrow after
// it: an exception that leaves a parallel region ends the program
// (std::terminate), so a bad image would abort instead of being reported.
//
//   FirstError error;
//   #pragma omp parallel for
//   for (...) error.run([&] { work(i); });
//   error.rethrow();
//
// Once one body has thrown, the remaining bodies are skipped.
#pragma once
#include <atomic>
#include <exception>
#include <mutex>

namespace dome {

class FirstError {
 public:
  template <typename Body>
  void run(Body&& body) noexcept {
    if (failed_.load(std::memory_order_relaxed)) return;
    try {
      body();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
    }
  }
  bool failed() const { return failed_.load(std::memory_order_relaxed); }
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::exception_ptr error_;
};

}  // namespace dome
