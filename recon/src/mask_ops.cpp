#include "mask_ops.h"

#include <algorithm>
#include <vector>

namespace dome::recon::maskops {

Mask morph(const Mask& in, int r, bool dilate) {
  Mask tmp(in.width, in.height), out(in.width, in.height);
  auto pass = [&](const Mask& src, Mask& dst, bool horizontal) {
    for (int y = 0; y < src.height; ++y)
      for (int x = 0; x < src.width; ++x) {
        uint8_t v = dilate ? 0 : 1;
        for (int d = -r; d <= r; ++d) {
          int xx = horizontal ? x + d : x, yy = horizontal ? y : y + d;
          uint8_t s = (xx < 0 || yy < 0 || xx >= src.width || yy >= src.height) ? 0 : src.at(xx, yy);
          v = dilate ? std::max(v, s) : std::min(v, s);
        }
        dst.at(x, y) = v;
      }
  };
  pass(in, tmp, true);
  pass(tmp, out, false);
  return out;
}

void removeComponents(Mask& mask, uint8_t value,
                      const std::function<bool(size_t, bool, const std::vector<int>&)>& remove) {
  std::vector<uint8_t> seen(mask.pixels.size(), 0);
  std::vector<int> stack, members;
  const bool eight = value == 1;
  for (int y0 = 0; y0 < mask.height; ++y0)
    for (int x0 = 0; x0 < mask.width; ++x0) {
      size_t start = size_t(y0) * mask.width + x0;
      if (mask.pixels[start] != value || seen[start]) continue;
      members.clear();
      stack.assign(1, int(start));
      seen[start] = 1;
      bool touchesBorder = false;
      while (!stack.empty()) {
        int p = stack.back();
        stack.pop_back();
        members.push_back(p);
        int x = p % mask.width, y = p / mask.width;
        if (x == 0 || y == 0 || x == mask.width - 1 || y == mask.height - 1) touchesBorder = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0)) continue;
            int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= mask.width || yy >= mask.height) continue;
            size_t q = size_t(yy) * mask.width + xx;
            if (mask.pixels[q] == value && !seen[q]) seen[q] = 1, stack.push_back(int(q));
          }
      }
      if (remove(members.size(), touchesBorder, members))
        for (int p : members) mask.pixels[p] = uint8_t(!value);
    }
}

Mask reconstruct(const Mask& seeds, const Mask& within) {
  Mask out(within.width, within.height);
  std::vector<int> stack;
  for (size_t i = 0; i < seeds.pixels.size(); ++i)
    if (seeds.pixels[i] && within.pixels[i] && !out.pixels[i]) out.pixels[i] = 1, stack.push_back(int(i));
  while (!stack.empty()) {
    int p = stack.back();
    stack.pop_back();
    int x = p % within.width, y = p / within.width;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= within.width || yy >= within.height) continue;
        size_t q = size_t(yy) * within.width + xx;
        if (within.pixels[q] && !out.pixels[q]) out.pixels[q] = 1, stack.push_back(int(q));
      }
  }
  return out;
}

void dropThinComponents(Mask& mask) {
  Mask cores = morph(mask, 1, false);  // centres of 3 x 3 inside squares
  removeComponents(mask, 1, [&](size_t, bool, const std::vector<int>& members) {
    for (int p : members)
      if (cores.pixels[p]) return false;
    return true;
  });
}

}  // namespace dome::recon::maskops
