#include "dome/btf/atlas_packing.h"

#include "dome/datasets/random.h"

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <cmath>

namespace dome::btf {
namespace {

// Random convex charts (fans of triangles over a few points on an ellipse).
struct Charts {
  std::vector<std::vector<Eigen::Vector2d>> uv;
  std::vector<std::vector<Eigen::Vector3i>> tris;
};
Charts randomCharts(int n, uint64_t seed) {
  Charts c;
  Rng rng(seed);
  for (int k = 0; k < n; ++k) {
    const double a = 0.002 + 0.02 * rng.uniformDouble(), b = 0.002 + 0.01 * rng.uniformDouble();
    const double phase = 2 * M_PI * rng.uniformDouble();
    const Eigen::Vector2d centre(rng.uniformDouble(), rng.uniformDouble());
    std::vector<Eigen::Vector2d> p{centre};
    const int m = 5 + int(rng.uniformInt(6));
    for (int i = 0; i < m; ++i) {
      const double t = 2 * M_PI * i / m;
      p.push_back(centre + Eigen::Rotation2Dd(phase) * Eigen::Vector2d(a * std::cos(t), b * std::sin(t)));
    }
    std::vector<Eigen::Vector3i> t;
    for (int i = 0; i < m; ++i) t.emplace_back(0, 1 + i, 1 + (i + 1) % m);
    c.uv.push_back(p);
    c.tris.push_back(t);
  }
  return c;
}

bool pointInTriangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  auto side = [](const Eigen::Vector2d& o, const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    return (u.x() - o.x()) * (v.y() - o.y()) - (u.y() - o.y()) * (v.x() - o.x());
  };
  const double d1 = side(a, b, p), d2 = side(b, c, p), d3 = side(c, a, p);
  return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}

// The chart owning each texel whose centre is within `reach` texels (in each
// axis) of one of its triangles, by sampling: reach 0.5 gives the texels a
// chart touches, reach = gutter those its bilinear lookups read. A square
// counts as touched when one of its 17 x 17 grid points is in a triangle,
// or a triangle's corner or one of 64 points along each edge is in the square.
// Every such texel must lie in the atlas, and none may belong to two charts.
std::vector<int> rasterise(const AtlasLayout& layout, const Charts& charts, double reach = 0.5) {
  std::vector<int> owner(size_t(layout.width) * layout.height, -1);
  for (size_t c = 0; c < charts.uv.size(); ++c)
    for (const Eigen::Vector3i& t : charts.tris[c]) {
      Eigen::Vector2d v[3];
      for (int i = 0; i < 3; ++i) v[i] = atlasFromChart(layout, int(c), charts.uv[c][t[i]]);
      const Eigen::Vector2d lo = v[0].cwiseMin(v[1]).cwiseMin(v[2]), hi = v[0].cwiseMax(v[1]).cwiseMax(v[2]);
      for (int j = int(std::floor(lo.y() - reach)) - 1; j <= int(std::floor(hi.y() + reach)) + 1; ++j)
        for (int i = int(std::floor(lo.x() - reach)) - 1; i <= int(std::floor(hi.x() + reach)) + 1; ++i) {
          const double x0 = i + 0.5 - reach, y0 = j + 0.5 - reach, side = 2 * reach;
          auto inSquare = [&](const Eigen::Vector2d& q) { return q.x() >= x0 && q.x() <= x0 + side && q.y() >= y0 && q.y() <= y0 + side; };
          bool touched = false;
          for (int s = 0; s <= 16 && !touched; ++s)
            for (int r = 0; r <= 16 && !touched; ++r)
              touched = pointInTriangle(Eigen::Vector2d(x0 + side * r / 16, y0 + side * s / 16), v[0], v[1], v[2]);
          for (int e = 0; e < 3 && !touched; ++e)
            for (int k = 0; k <= 64 && !touched; ++k) touched = inSquare(v[e] + (v[(e + 1) % 3] - v[e]) * (k / 64.0));
          if (!touched) continue;
          EXPECT_TRUE(i >= 0 && j >= 0 && i < layout.width && j < layout.height) << i << " " << j;
          if (!(i >= 0 && j >= 0 && i < layout.width && j < layout.height)) continue;
          int& o = owner[size_t(j) * layout.width + i];
          EXPECT_TRUE(o == -1 || o == int(c)) << "texel " << i << "," << j << " in charts " << o << " and " << c << " (reach " << reach << ")";
          o = int(c);
        }
    }
  return owner;
}

// No texel in two charts, and no texel that one chart's bilinear lookups
// read in another chart or its gutter.
void expectGutters(const AtlasLayout& layout, const Charts& charts) {
  rasterise(layout, charts, 0.5);
  if (layout.gutter >= 1) rasterise(layout, charts, layout.gutter);
}

TEST(AtlasPacking, MinimalRectangleOfARotatedRectangle) {
  std::vector<Eigen::Vector2d> p;
  const Eigen::Rotation2Dd rot(0.52);
  for (double x : {0.0, 3.0})
    for (double y : {0.0, 1.0}) p.push_back(rot * Eigen::Vector2d(x, y) + Eigen::Vector2d(5, -2));
  p.push_back(rot * Eigen::Vector2d(1.5, 0.5) + Eigen::Vector2d(5, -2));  // interior point
  const double angle = minimalAreaRectangleAngle(p);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const Eigen::Vector2d& q : p) {
    const Eigen::Vector2d r = Eigen::Rotation2Dd(angle) * q;
    lo = lo.cwiseMin(r), hi = hi.cwiseMax(r);
  }
  EXPECT_NEAR(hi.x() - lo.x(), 3.0, 1e-9);  // wider than tall
  EXPECT_NEAR(hi.y() - lo.y(), 1.0, 1e-9);
}

TEST(AtlasPacking, NoOverlapsAndGuttersAtATexelSize) {
  const Charts charts = randomCharts(60, 3);
  for (int gutter : {1, 3}) {
    AtlasPackingOptions options;
    options.texelSize = 0.0005;
    options.gutter = gutter;
    const AtlasLayout layout = packCharts(charts.uv, charts.tris, options);
    EXPECT_EQ(layout.texelSize, 0.0005);
    EXPECT_GT(layout.packedFraction, 0.5);
    EXPECT_LE(layout.packedFraction, 1.0);
    expectGutters(layout, charts);
    // The map into the atlas is a similarity with scale 1 / texelSize.
    for (size_t c = 0; c < charts.uv.size(); ++c) {
      const Eigen::Vector2d d = atlasFromChart(layout, int(c), charts.uv[c][1]) - atlasFromChart(layout, int(c), charts.uv[c][2]);
      EXPECT_NEAR(d.norm(), (charts.uv[c][1] - charts.uv[c][2]).norm() / 0.0005, 1e-9);
    }
  }
}

TEST(AtlasPacking, FitsAGivenResolution) {
  const Charts charts = randomCharts(40, 9);
  AtlasPackingOptions options;
  options.atlasResolution = 200;
  options.gutter = 2;
  const AtlasLayout layout = packCharts(charts.uv, charts.tris, options);
  EXPECT_EQ(layout.width, 200);
  EXPECT_EQ(layout.height, 200);
  EXPECT_GT(layout.texelSize, 0);
  EXPECT_GT(layout.packedFraction, 0.4);
  expectGutters(layout, charts);
  // A far too small atlas is refused.
  options.atlasResolution = 8;
  EXPECT_ANY_THROW(packCharts(charts.uv, charts.tris, options));
  EXPECT_ANY_THROW(packCharts(charts.uv, charts.tris, AtlasPackingOptions{}));
}

}  // namespace
}  // namespace dome::btf
