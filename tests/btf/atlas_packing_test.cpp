#include "dome/btf/atlas_packing.h"

#include "dome/datasets/random.h"
#include "param_test_meshes.h"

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

// No texel in two charts, none outside the atlas, and no texel that one
// chart's bilinear lookups read in another chart or its gutter (sampled,
// independently of the packer's rasterisation).
void expectGutters(const AtlasLayout& layout, const Charts& charts) {
  std::vector<std::vector<std::array<Eigen::Vector2d, 3>>> atlas(charts.uv.size());
  for (size_t c = 0; c < charts.uv.size(); ++c)
    for (const Eigen::Vector3i& t : charts.tris[c])
      atlas[c].push_back({atlasFromChart(layout, int(c), charts.uv[c][t[0]]), atlasFromChart(layout, int(c), charts.uv[c][t[1]]),
                          atlasFromChart(layout, int(c), charts.uv[c][t[2]])});
  for (double reach : {0.5, double(layout.gutter)}) {
    if (reach < 0.5) continue;
    const testing::TexelOwners owners = testing::texelOwners(layout.width, layout.height, atlas, reach);
    EXPECT_EQ(owners.outside, 0) << "reach " << reach;
    EXPECT_EQ(owners.shared, 0) << "reach " << reach;
  }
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
