#include "dome/btf/chart_flattening.h"

#include "dome/btf/map_distortion.h"
#include "dome/datasets/shapes.h"
#include "param_test_meshes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

namespace dome::btf {
namespace {

using testing::makeCylinder;
using testing::makePlanePatch;
using testing::positionsOf;

// Largest relative difference between uv and surface lengths over all edges.
double maxEdgeLengthError(const FlatChart& c) {
  double worst = 0;
  for (const Eigen::Vector3i& t : c.triangles)
    for (int i = 0; i < 3; ++i) {
      const int a = t[i], b = t[(i + 1) % 3];
      const double l3 = (c.positions[a] - c.positions[b]).norm(), l2 = (c.uv[a] - c.uv[b]).norm();
      worst = std::max(worst, std::abs(l2 - l3) / l3);
    }
  return worst;
}

std::vector<int> allFaces(const TriangleMesh& m) {
  std::vector<int> f(m.triangleCount());
  std::iota(f.begin(), f.end(), 0);
  return f;
}

TEST(ChartFlattening, PlanePatchFlattensWithZeroDistortion) {
  const TriangleMesh plane = makePlanePatch(12, 9, 0.1, Eigen::Vector3d(0.3, 0.1, -0.2));
  // LSCM alone, pinned at the true distance, reproduces a plane exactly.
  FlatChart lscm = flattenChart(plane, allFaces(plane), {0});
  EXPECT_FALSE(lscm.arap);
  EXPECT_LT(maxEdgeLengthError(lscm), 1e-9);
  FlatChart chart = flattenChart(plane, allFaces(plane), {});
  EXPECT_TRUE(chart.arap);
  EXPECT_TRUE(chart.valid());
  EXPECT_LT(maxEdgeLengthError(chart), 1e-9);
  // All pairwise distances, not only edges (a rigid motion of the plane).
  double worst = 0;
  for (size_t a = 0; a < chart.uv.size(); a += 7)
    for (size_t b = 0; b < chart.uv.size(); ++b)
      worst = std::max(worst, std::abs((chart.uv[a] - chart.uv[b]).norm() - (chart.positions[a] - chart.positions[b]).norm()));
  EXPECT_LT(worst, 1e-9);
  const DistortionStats d = measureDistortion(chart.positions, chart.triangles, chart.uv);
  EXPECT_NEAR(d.scale, 1.0, 1e-9);
  EXPECT_NEAR(d.areaMax, 1.0, 1e-9);
  EXPECT_NEAR(d.areaMin, 1.0, 1e-9);
  EXPECT_NEAR(d.angleMax, 1.0, 1e-9);
}

TEST(ChartFlattening, CylinderSegmentIsIsometricAfterArap) {
  const TriangleMesh cylinder = makeCylinder(0.5, 2.6, 1.0, 30, 10);
  const FlatChart lscm = flattenChart(cylinder, allFaces(cylinder), {0});
  // LSCM is conformal but pinned at the chord, so shrunk: not isometric.
  EXPECT_GT(maxEdgeLengthError(lscm), 1e-2);
  EXPECT_NEAR(measureDistortion(lscm.positions, lscm.triangles, lscm.uv).angleMax, 1.0, 1e-5);
  const FlatChart chart = flattenChart(cylinder, allFaces(cylinder), {});
  EXPECT_TRUE(chart.arap);
  EXPECT_TRUE(chart.valid());
  EXPECT_LT(maxEdgeLengthError(chart), 1e-5);
  // Unrolled: the rulings keep length h and the arc becomes r * angle.
  auto uvOf = [&](int meshVertex) {
    const auto it = std::find(chart.meshVertex.begin(), chart.meshVertex.end(), meshVertex);
    return chart.uv[it - chart.meshVertex.begin()];
  };
  const Eigen::Vector2d corner = uvOf(0), end = uvOf(30), top = uvOf(31 * 10);
  EXPECT_NEAR((top - corner).norm(), 1.0, 1e-5);
  // The bottom row is 30 chords 2 r sin(step / 2), unrolled onto a line.
  EXPECT_NEAR((end - corner).norm(), 30 * 2 * 0.5 * std::sin(2.6 / 30 / 2), 1e-5);
}

TEST(ChartFlattening, ArapReducesAreaDistortionOfASphericalCap) {
  // Upper part of an icosphere: a disc with positive curvature.
  const TriangleMesh sphere = makeIcosphere(1.0, 3);
  std::vector<int> cap;
  for (size_t f = 0; f < sphere.triangleCount(); ++f) {
    const Eigen::Vector3i& t = sphere.triangles[f];
    if ((sphere.positions[t[0]] + sphere.positions[t[1]] + sphere.positions[t[2]]).z() / 3 > 0.3) cap.push_back(int(f));
  }
  const FlatChart lscm = flattenChart(sphere, cap, {0});
  const FlatChart arap = flattenChart(sphere, cap, {});
  ASSERT_TRUE(lscm.valid());
  ASSERT_TRUE(arap.valid());
  EXPECT_TRUE(arap.arap);
  const DistortionStats dl = measureDistortion(lscm.positions, lscm.triangles, lscm.uv);
  const DistortionStats da = measureDistortion(arap.positions, arap.triangles, arap.uv);
  EXPECT_LT(da.areaSymmetricMean, dl.areaSymmetricMean);
  EXPECT_LT(da.areaMax / da.areaMin, dl.areaMax / dl.areaMin);
  EXPECT_EQ(da.flipped, 0);
  // ARAP keeps the surface scale: uv area close to the surface area.
  EXPECT_NEAR(da.scale, 1.0, 0.1);
}

TEST(ChartFlattening, FlipsAndBoundaryOverlapAreDetected) {
  // A ring strip in uv; over 1.25 turns it overlaps itself without flips.
  auto strip = [](double turns, std::vector<Eigen::Vector3i>& tris) {
    std::vector<Eigen::Vector2d> uv;
    const int n = 60;
    for (int i = 0; i <= n; ++i) {
      const double a = 2 * M_PI * turns * i / n;
      uv.emplace_back(std::cos(a), std::sin(a));
      uv.emplace_back(1.3 * std::cos(a), 1.3 * std::sin(a));
    }
    tris.clear();
    for (int i = 0; i < n; ++i) {
      tris.emplace_back(2 * i + 1, 2 * i + 3, 2 * i + 2);
      tris.emplace_back(2 * i + 1, 2 * i + 2, 2 * i);
    }
    return uv;
  };
  std::vector<Eigen::Vector3i> tris;
  std::vector<Eigen::Vector2d> uv = strip(0.75, tris);
  // Orient counter-clockwise whichever way the strip was written.
  EXPECT_TRUE(countFlippedTriangles(tris, uv) == 0 || countFlippedTriangles(tris, uv) == int(tris.size()));
  if (countFlippedTriangles(tris, uv) != 0)
    for (Eigen::Vector3i& t : tris) std::swap(t[1], t[2]);
  EXPECT_EQ(countFlippedTriangles(tris, uv), 0);
  EXPECT_FALSE(boundaryOverlaps(tris, uv));
  uv = strip(1.25, tris);
  if (countFlippedTriangles(tris, uv) != 0)
    for (Eigen::Vector3i& t : tris) std::swap(t[1], t[2]);
  EXPECT_EQ(countFlippedTriangles(tris, uv), 0);
  EXPECT_TRUE(boundaryOverlaps(tris, uv));
  for (Eigen::Vector2d& p : uv) p.x() = -p.x();
  EXPECT_EQ(countFlippedTriangles(tris, uv), int(tris.size()));
}

}  // namespace
}  // namespace dome::btf
