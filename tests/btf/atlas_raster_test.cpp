#include "dome/btf/atlas_raster.h"

#include "dome/datasets/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace dome::btf {
namespace {

TexelMask randomMask(Rng& rng, int w, int h, double density) {
  TexelMask m;
  m.width = w, m.height = h;
  m.set.assign(size_t(w) * size_t(h), 0);
  for (uint8_t& s : m.set) s = rng.uniformDouble() < density;
  return m;
}

// Point in the closed triangle.
bool inTriangle(const Eigen::Vector2d& p, const Eigen::Vector2d* v) {
  double s[3];
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector2d a = v[e], b = v[(e + 1) % 3];
    s[e] = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
  }
  return (s[0] >= 0 && s[1] >= 0 && s[2] >= 0) || (s[0] <= 0 && s[1] <= 0 && s[2] <= 0);
}

// Rasterisation against dense sampling: every texel a triangle's points fall
// in is set (superset), and every set texel is within the margin of one.
TEST(AtlasRaster, RasterisationCoversEveryTouchedTexel) {
  Rng rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Eigen::Vector2d> p;
    for (int i = 0; i < 3; ++i) p.emplace_back(12 * rng.uniformDouble(), 9 * rng.uniformDouble());
    const TexelMask m = rasteriseTriangles(p, {{0, 1, 2}}, 12, 9, 1e-3);
    TexelMask sampled = m;
    std::fill(sampled.set.begin(), sampled.set.end(), 0);
    const int steps = 600;
    for (int a = 0; a <= steps; ++a)
      for (int b = 0; a + b <= steps; ++b) {
        const Eigen::Vector2d q = p[0] + (p[1] - p[0]) * a / steps + (p[2] - p[0]) * b / steps;
        const int i = std::min(11, int(q.x())), j = std::min(8, int(q.y()));
        sampled.set[size_t(j) * 12 + size_t(i)] = 1;
        EXPECT_TRUE(m.at(i, j)) << "trial " << trial << " texel " << i << "," << j;
      }
    // A set texel without a sample must still come within the margin of
    // the triangle: a square corner inside it, or an edge near the square.
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 12; ++i) {
        if (!m.at(i, j) || sampled.at(i, j)) continue;
        bool near = false;
        for (int c = 0; c < 4 && !near; ++c) near = inTriangle(Eigen::Vector2d(i + c % 2, j + c / 2), p.data());
        for (int e = 0; e < 3 && !near; ++e) {
          const Eigen::Vector2d a = p[e], d = p[(e + 1) % 3] - p[e];
          const int n = 20000;
          for (int t = 0; t <= n && !near; ++t) {
            const Eigen::Vector2d q = a + d * (double(t) / n);
            const Eigen::Vector2d c(std::clamp(q.x(), double(i), i + 1.0), std::clamp(q.y(), double(j), j + 1.0));
            near = (q - c).norm() <= 1.5e-3 + d.norm() / n;
          }
        }
        EXPECT_TRUE(near) << "trial " << trial << " texel " << i << "," << j << " set but not touched";
      }
  }
}

// A quarter turn of the mask is the mask of the turned points.
TEST(AtlasRaster, RotationMatchesTheContinuousQuarterTurn) {
  Rng rng(8);
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 4; ++i) p.emplace_back(7.3 * rng.uniformDouble(), 4.6 * rng.uniformDouble());
  p.emplace_back(0, 0), p.emplace_back(7.3, 4.6);
  const std::vector<Eigen::Vector3i> tris{{0, 1, 2}, {1, 2, 3}, {0, 3, 4}, {2, 5, 1}};
  TexelMask m = rasteriseTriangles(p, tris, 8, 5, 1e-3);
  std::vector<Eigen::Vector2d> q = p;
  for (int k = 1; k <= 4; ++k) {
    const int h = k % 2 ? 5 : 8;  // height of the grid turned k - 1 times
    for (Eigen::Vector2d& v : q) v = Eigen::Vector2d(h - v.y(), v.x());
    const TexelMask turned = rotateMask(m, k);
    const TexelMask direct = rasteriseTriangles(q, tris, turned.width, turned.height, 1e-3);
    EXPECT_EQ(turned.set, direct.set) << k << " turns";
  }
  EXPECT_EQ(rotateMask(m, 4).set, m.set);
}

// The lowest, leftmost fit against a brute-force search over every position,
// on strips filled by random masks at random places (holes included).
TEST(AtlasRaster, LowestFitIsTheBruteForceBottomLeftPosition) {
  Rng rng(11);
  for (int width : {37, 64, 130}) {
    StripOccupancy strip(width);
    for (int step = 0; step < 60; ++step) {
      const TexelMask m = randomMask(rng, 1 + int(rng.uniformInt(12)), 1 + int(rng.uniformInt(9)), 0.6);
      if (step % 3 == 0) {
        // A random free place anywhere (leaves holes).
        const Eigen::Vector2i at(int(rng.uniformInt(uint32_t(std::max(1, width - m.width + 1)))),
                                 int(rng.uniformInt(uint32_t(strip.height() + 3))));
        if (m.width <= width && strip.fits(m, at)) strip.occupy(m, at);
        continue;
      }
      const Eigen::Vector2i found = strip.lowestFit(m);
      Eigen::Vector2i expected(-1, -1);
      for (int y = 0; y <= strip.height() && expected.x() < 0; ++y)
        for (int x = 0; x + m.width <= width && expected.x() < 0; ++x)
          if (strip.fits(m, {x, y})) expected = {x, y};
      ASSERT_EQ(found, expected) << "width " << width << " step " << step;
      strip.occupy(m, found);
      for (int j = 0; j < m.height; ++j)
        for (int i = 0; i < m.width; ++i) {
          if (m.at(i, j)) {
            EXPECT_TRUE(strip.occupied(found.x() + i, found.y() + j));
          }
        }
    }
  }
  StripOccupancy narrow(4);
  TexelMask wide;
  wide.width = 5, wide.height = 1, wide.set.assign(5, 1);
  EXPECT_EQ(narrow.lowestFit(wide), Eigen::Vector2i(-1, -1));
}

}  // namespace
}  // namespace dome::btf
