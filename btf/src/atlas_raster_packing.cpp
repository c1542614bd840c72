#include "dome/btf/atlas_raster.h"

#include <algorithm>
#include <cmath>

namespace dome::btf {
namespace {

// Whether the triangle meets the square [x0, x1] x [y0, y1] (separating
// axes: the square's axes through the caller's bounding box, then the
// triangle's edge normals). A degenerate triangle is tested by its box alone.
bool triangleMeetsSquare(const Eigen::Vector2d* v, double x0, double y0, double x1, double y1) {
  const Eigen::Vector2d corner[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector2d d = v[(e + 1) % 3] - v[e];
    const Eigen::Vector2d axis(-d.y(), d.x());
    double tmin = 1e300, tmax = -1e300, bmin = 1e300, bmax = -1e300;
    for (int k = 0; k < 3; ++k) tmin = std::min(tmin, axis.dot(v[k])), tmax = std::max(tmax, axis.dot(v[k]));
    for (const Eigen::Vector2d& c : corner) bmin = std::min(bmin, axis.dot(c)), bmax = std::max(bmax, axis.dot(c));
    if (bmax < tmin || bmin > tmax) return false;
  }
  return true;
}

// dst |= src shifted towards lower bit indices by s bits (bit x of the result
// is bit x + s of src), over `words` words.
void orShiftedDown(uint64_t* dst, const uint64_t* src, int s, int words) {
  const int q = s >> 6, b = s & 63;
  for (int w = 0; w + q < words; ++w) {
    uint64_t v = src[w + q] >> b;
    if (b && w + q + 1 < words) v |= src[w + q + 1] << (64 - b);
    dst[w] |= v;
  }
}

int floorLog2(int v) {
  int k = 0;
  while ((2 << k) <= v) ++k;
  return k;
}

}  // namespace

size_t TexelMask::count() const { return size_t(std::count(set.begin(), set.end(), uint8_t(1))); }

TexelMask rasteriseTriangles(const std::vector<Eigen::Vector2d>& points, const std::vector<Eigen::Vector3i>& triangles,
                             int width, int height, double margin) {
  TexelMask m;
  m.width = width, m.height = height;
  m.set.assign(size_t(width) * size_t(height), 0);
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector2d v[3] = {points[t[0]], points[t[1]], points[t[2]]};
    const Eigen::Vector2d lo = v[0].cwiseMin(v[1]).cwiseMin(v[2]), hi = v[0].cwiseMax(v[1]).cwiseMax(v[2]);
    const int i0 = std::max(0, int(std::floor(lo.x() - margin)) - 1), i1 = std::min(width - 1, int(std::floor(hi.x() + margin)));
    const int j0 = std::max(0, int(std::floor(lo.y() - margin)) - 1), j1 = std::min(height - 1, int(std::floor(hi.y() + margin)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        uint8_t& s = m.set[size_t(j) * size_t(width) + size_t(i)];
        if (s) continue;
        const double x0 = i - margin, x1 = i + 1 + margin, y0 = j - margin, y1 = j + 1 + margin;
        if (hi.x() < x0 || lo.x() > x1 || hi.y() < y0 || lo.y() > y1) continue;
        if (triangleMeetsSquare(v, x0, y0, x1, y1)) s = 1;
      }
  }
  return m;
}

TexelMask rotateMask(const TexelMask& mask, int turns) {
  TexelMask m = mask;
  for (int t = 0; t < ((turns % 4) + 4) % 4; ++t) {
    TexelMask r;
    r.width = m.height, r.height = m.width;
    r.set.assign(m.set.size(), 0);
    for (int j = 0; j < m.height; ++j)
      for (int i = 0; i < m.width; ++i)
        if (m.at(i, j)) r.set[size_t(i) * size_t(r.width) + size_t(m.height - 1 - j)] = 1;
    m = std::move(r);
  }
  return m;
}

StripOccupancy::StripOccupancy(int width)
    : width_(std::max(1, width)), words_((std::max(1, width) + 63) / 64), levels_(floorLog2(std::max(1, width)) + 1) {}

bool StripOccupancy::occupied(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height()) return false;
  return (rows_[size_t(y)][size_t(x >> 6)] >> (x & 63)) & 1;
}

void StripOccupancy::refresh(int y) {
  uint64_t* row = rows_[size_t(y)].data();
  for (int k = 1; k < levels_; ++k) {
    uint64_t* dst = row + size_t(k) * size_t(words_);
    const uint64_t* src = dst - words_;
    std::copy(src, src + words_, dst);
    orShiftedDown(dst, src, 1 << (k - 1), words_);
  }
  int longest = 0, run = 0;
  for (int x = 0; x < width_; ++x) {
    run = ((row[x >> 6] >> (x & 63)) & 1) ? 0 : run + 1;
    longest = std::max(longest, run);
  }
  longestFree_[size_t(y)] = longest;
}

bool StripOccupancy::fits(const TexelMask& mask, const Eigen::Vector2i& at) const {
  if (at.x() < 0 || at.y() < 0 || at.x() + mask.width > width_) return false;
  for (int j = 0; j < mask.height; ++j)
    for (int i = 0; i < mask.width; ++i)
      if (mask.at(i, j) && occupied(at.x() + i, at.y() + j)) return false;
  return true;
}

void StripOccupancy::occupy(const TexelMask& mask, const Eigen::Vector2i& at) {
  const int top = at.y() + mask.height;
  while (height() < top) {
    rows_.emplace_back(size_t(levels_) * size_t(words_), 0);
    longestFree_.push_back(width_);
  }
  for (int j = 0; j < mask.height; ++j) {
    uint64_t* row = rows_[size_t(at.y() + j)].data();
    for (int i = 0; i < mask.width; ++i)
      if (mask.at(i, j)) {
        const int x = at.x() + i;
        row[x >> 6] |= uint64_t(1) << (x & 63);
      }
    refresh(at.y() + j);
  }
}

Eigen::Vector2i StripOccupancy::lowestFit(const TexelMask& mask) const {
  const int maxX = width_ - mask.width;
  if (maxX < 0) return {-1, -1};
  // Runs of set texels per mask row.
  struct Run {
    int row, start, length;
  };
  std::vector<Run> runs;
  std::vector<int> longest(size_t(mask.height), 0);
  for (int j = 0; j < mask.height; ++j)
    for (int i = 0; i < mask.width;) {
      if (!mask.at(i, j)) {
        ++i;
        continue;
      }
      int e = i;
      while (e < mask.width && mask.at(e, j)) ++e;
      runs.push_back({j, i, e - i});
      longest[size_t(j)] = std::max(longest[size_t(j)], e - i);
      i = e;
    }
  // Candidate positions x in [0, maxX]: bits of `blocked` set where the mask
  // at (x, y) meets an occupied texel.
  const int candidateWords = maxX / 64 + 1;
  const uint64_t lastMask = (maxX & 63) == 63 ? ~uint64_t(0) : ((uint64_t(1) << ((maxX & 63) + 1)) - 1);
  std::vector<uint64_t> blocked(static_cast<size_t>(words_), 0);
  auto allBlocked = [&] {
    for (int w = 0; w + 1 < candidateWords; ++w)
      if (~blocked[size_t(w)]) return false;
    return (blocked[size_t(candidateWords - 1)] & lastMask) == lastMask;
  };
  for (int y = 0; y <= height(); ++y) {
    bool possible = true;
    for (int j = 0; j < mask.height && possible; ++j)
      if (y + j < height() && longestFree_[size_t(y + j)] < longest[size_t(j)]) possible = false;
    if (!possible) continue;
    std::fill(blocked.begin(), blocked.end(), 0);
    bool full = false;
    for (size_t r = 0; r < runs.size() && !full; ++r) {
      const Run& run = runs[r];
      if (y + run.row >= height()) break;  // rows are in order: the rest are above the occupied part
      // Texels start .. start + length - 1 of row y + row: the OR of the
      // 2^k-windows at start and at start + length - 2^k.
      const int k = floorLog2(run.length);
      const uint64_t* level = rows_[size_t(y + run.row)].data() + size_t(k) * size_t(words_);
      orShiftedDown(blocked.data(), level, run.start, words_);
      orShiftedDown(blocked.data(), level, run.start + run.length - (1 << k), words_);
      if (r + 1 == runs.size() || runs[r + 1].row != run.row) full = allBlocked();
    }
    if (full) continue;
    for (int w = 0; w < candidateWords; ++w) {
      uint64_t freeBits = ~blocked[size_t(w)];
      if (w + 1 == candidateWords) freeBits &= lastMask;
      if (freeBits) return {64 * w + __builtin_ctzll(freeBits), y};
    }
  }
  return {0, height()};  // not reached: at the height the strip is empty
}

}  // namespace dome::btf
