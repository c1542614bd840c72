// A binary silhouette mask of one camera.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dome::recon {

struct Mask {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  // 1 inside, 0 outside; row-major, top row first

  Mask() = default;
  Mask(int w, int h, uint8_t value = 0) : width(w), height(h), pixels(size_t(w) * h, value) {}
  uint8_t at(int x, int y) const { return pixels[size_t(y) * width + x]; }
  uint8_t& at(int x, int y) { return pixels[size_t(y) * width + x]; }
  size_t insideCount() const;
};

}  // namespace dome::recon
