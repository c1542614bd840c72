// Internal: wall-clock seconds since a steady_clock time point (figures in reports).
#pragma once
#include <chrono>

namespace dome::btf {

inline double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace dome::btf
