#include "dome/btf/map_distortion.h"

#include "param_test_meshes.h"

#include <gtest/gtest.h>

namespace dome::btf {
namespace {

using testing::makePlanePatch;
using testing::positionsOf;

TEST(MapDistortion, SingularValuesOfRotatedAnisotropicScale) {
  const Eigen::Vector3d p0(0, 0, 0), p1(1, 0, 0), p2(0.3, 0.8, 0);
  const Eigen::Rotation2Dd rot(0.4);
  auto map = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(rot * Eigen::Vector2d(3 * p.x(), 0.5 * p.y())); };
  const Eigen::Vector2d s = triangleSingularValues(p0, p1, p2, map(p0), map(p1), map(p2));
  EXPECT_NEAR(s.x(), 3.0, 1e-12);
  EXPECT_NEAR(s.y(), 0.5, 1e-12);
  // Mirrored: the second value changes sign.
  auto mirror = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(-map(p).x(), map(p).y()); };
  const Eigen::Vector2d m = triangleSingularValues(p0, p1, p2, mirror(p0), mirror(p1), mirror(p2));
  EXPECT_NEAR(m.x(), 3.0, 1e-12);
  EXPECT_NEAR(m.y(), -0.5, 1e-12);
}

TEST(MapDistortion, AnisotropicallyScaledPlaneHasAnalyticValues) {
  std::vector<Eigen::Vector2d> q;
  const TriangleMesh plane = makePlanePatch(8, 6, 0.1, Eigen::Vector3d(0.2, -0.1, 0.3), &q);
  const double a = 2.0, b = 0.5;
  std::vector<Eigen::Vector2d> uv;
  for (const Eigen::Vector2d& p : q) uv.emplace_back(a * p.x(), b * p.y());
  const DistortionStats d = measureDistortion(positionsOf(plane), plane.triangles, uv);
  EXPECT_EQ(d.flipped, 0);
  EXPECT_EQ(d.triangles, int(plane.triangleCount()));
  EXPECT_NEAR(d.surfaceArea, 0.8 * 0.6, 1e-6);
  EXPECT_NEAR(d.scale, a * b, 1e-6);
  // Every triangle: sigma = (a, b); area a b / (a b) = 1, angle a / b = 4.
  EXPECT_NEAR(d.areaMean, 1.0, 1e-6);
  EXPECT_NEAR(d.areaMin, 1.0, 1e-6);
  EXPECT_NEAR(d.areaMax, 1.0, 1e-6);
  EXPECT_NEAR(d.angleMean, a / b, 1e-5);
  EXPECT_NEAR(d.angleMax, a / b, 1e-5);
  // With a given scale the area figure is relative to it.
  EXPECT_NEAR(measureDistortion(positionsOf(plane), plane.triangles, uv, 0.5).areaMean, 2.0, 1e-5);
}

TEST(MapDistortion, TwoScalesNormalisedByTheGlobalScale) {
  // Left half of a plane mapped with scale 1, right half with scale 2
  // (vertices of the right half duplicated, as across a seam).
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3i> tris;
  auto quad = [&](double x0, double w, double s, double offset) {
    const int b = int(p.size());
    for (Eigen::Vector2d c : {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0), Eigen::Vector2d(w, 1), Eigen::Vector2d(0, 1)}) {
      p.emplace_back(x0 + c.x(), c.y(), 0);
      uv.push_back(s * c + Eigen::Vector2d(offset, 0));
    }
    tris.emplace_back(b, b + 1, b + 2);
    tris.emplace_back(b, b + 2, b + 3);
  };
  quad(0, 1.0, 1.0, 0);   // area 1, sigma1 sigma2 = 1
  quad(1, 0.5, 2.0, 5);   // area 0.5, sigma1 sigma2 = 4
  const DistortionStats d = measureDistortion(p, tris, uv);
  const double scale = (1.0 * 1 + 0.5 * 4) / 1.5;
  EXPECT_NEAR(d.scale, scale, 1e-12);
  EXPECT_NEAR(d.areaMin, 1 / scale, 1e-12);
  EXPECT_NEAR(d.areaMax, 4 / scale, 1e-12);
  EXPECT_NEAR(d.areaMean, 1.0, 1e-12);  // sum A a / sum A = 1 by the choice of scale
  EXPECT_NEAR(d.areaSymmetricMean, (1.0 * scale + 0.5 * 4 / scale) / 1.5, 1e-12);
  EXPECT_NEAR(d.angleMean, 1.0, 1e-12);
  EXPECT_NEAR(d.angleMax, 1.0, 1e-12);
}

}  // namespace
}  // namespace dome::btf
