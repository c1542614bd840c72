// Texel masks of charts and their placement in an atlas by the texels they
// need, not by their bounding rectangles: a chart is rasterised
// conservatively (every texel it touches, or whose centre is within the
// gutter of it), and placed in a strip where its mask meets no other mask,
// holes between earlier charts included.
//
// Masks are in texels: texel (i, j) covers [i, i+1] x [j, j+1], j the row.
#pragma once
#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace dome::btf {

struct TexelMask {
  int width = 0, height = 0;
  std::vector<uint8_t> set;  // row major, 1 where covered

  bool at(int i, int j) const { return set[size_t(j) * size_t(width) + size_t(i)] != 0; }
  size_t count() const;
};

// Texels of a width x height grid whose square, grown by `margin` texels on
// each side, a triangle of the chart meets (points in texels; parts outside
// the grid are dropped). A small margin makes the mask a superset of the
// texels a later rasterisation of the same triangles finds after rounding.
TexelMask rasteriseTriangles(const std::vector<Eigen::Vector2d>& points, const std::vector<Eigen::Vector3i>& triangles,
                             int width, int height, double margin);

// The mask turned counter-clockwise by `turns` quarter turns: texel (i, j)
// of a w x h mask goes to (h - 1 - j, i) per turn, which is where the
// continuous map p -> (h - p.y, p.x) sends the texel's square.
TexelMask rotateMask(const TexelMask& mask, int turns);

// Occupied texels of a strip of fixed width and unbounded height, one bit per
// texel, with per row the OR of every 2^k texels to the right of each texel,
// so that a whole row of candidate positions is tested in a few word
// operations per mask row.
class StripOccupancy {
 public:
  explicit StripOccupancy(int width);

  // The lowest, then leftmost lower-left texel (x, y) where the mask meets no
  // occupied texel and lies inside the strip (0 <= x <= width - mask.width),
  // searching rows y >= 0 (the strip is empty above its height); (-1, -1)
  // when the mask is wider than the strip.
  Eigen::Vector2i lowestFit(const TexelMask& mask) const;
  bool fits(const TexelMask& mask, const Eigen::Vector2i& at) const;
  void occupy(const TexelMask& mask, const Eigen::Vector2i& at);

  int width() const { return width_; }
  int height() const { return int(rows_.size()); }  // rows that hold an occupied texel, and below
  bool occupied(int x, int y) const;

 private:
  void refresh(int y);
  int width_, words_, levels_;
  // Per row, levels_ bitsets of words_ words: level k holds at bit x the OR
  // of texels x .. x + 2^k - 1.
  std::vector<std::vector<uint64_t>> rows_;
  std::vector<int> longestFree_;  // per row, the longest run of free texels
};

}  // namespace dome::btf
