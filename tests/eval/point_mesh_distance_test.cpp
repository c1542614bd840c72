#include "dome/eval/point_mesh_distance.h"

#include "dome/datasets/random.h"
#include "dome/datasets/shapes.h"

#include <gtest/gtest.h>

namespace dome::eval {
namespace {

using Eigen::Vector3d;

TEST(ClosestPointOnTriangle, EachVoronoiRegion) {
  const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Face: straight down onto the plane.
  EXPECT_TRUE(closestPointOnTriangle({0.2, 0.3, 5}, a, b, c).isApprox(Vector3d(0.2, 0.3, 0)));
  // Vertices.
  EXPECT_TRUE(closestPointOnTriangle({-1, -2, 1}, a, b, c).isApprox(a));
  EXPECT_TRUE(closestPointOnTriangle({3, -0.5, 1}, a, b, c).isApprox(b));
  EXPECT_TRUE(closestPointOnTriangle({-0.5, 4, -1}, a, b, c).isApprox(c));
  // Edges ab, ac and bc.
  EXPECT_TRUE(closestPointOnTriangle({0.4, -2, 1}, a, b, c).isApprox(Vector3d(0.4, 0, 0)));
  EXPECT_TRUE(closestPointOnTriangle({-3, 0.7, 2}, a, b, c).isApprox(Vector3d(0, 0.7, 0)));
  EXPECT_TRUE(closestPointOnTriangle({1, 1, 0.5}, a, b, c).isApprox(Vector3d(0.5, 0.5, 0)));
}

TEST(ClosestPointOnTriangle, NoPointOfTheTriangleIsCloser) {
  // Independent check: a dense barycentric grid over random triangles never
  // beats the returned point, which lies on the triangle.
  Rng rng(7);
  auto random = [&]() -> Vector3d { return Vector3d(rng.uniformDouble(), rng.uniformDouble(), rng.uniformDouble()) * 2 - Vector3d::Ones(); };
  for (int trial = 0; trial < 200; ++trial) {
    Vector3d a = random(), b = random(), c = random(), p = 2 * random();
    Vector3d q = closestPointOnTriangle(p, a, b, c);
    const double d = (q - p).norm();
    // q is in the triangle's plane and inside it (barycentrics >= 0).
    Eigen::Matrix<double, 3, 2> basis;
    basis << b - a, c - a;
    Eigen::Vector2d uv = basis.colPivHouseholderQr().solve(q - a);
    EXPECT_NEAR((basis * uv + a - q).norm(), 0, 1e-9);
    EXPECT_GE(uv.x(), -1e-9);
    EXPECT_GE(uv.y(), -1e-9);
    EXPECT_LE(uv.sum(), 1 + 1e-9);
    const int n = 60;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        Vector3d s = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
        ASSERT_GE((s - p).norm(), d - 1e-12) << "trial " << trial;
      }
  }
}

TEST(ClosestPointOnTriangle, DegenerateTrianglesGiveAPointOnThem) {
  const Vector3d a(0, 0, 0), b(1, 0, 0);
  Vector3d q = closestPointOnTriangle({0.5, 1, 0}, a, b, b);  // a segment
  EXPECT_NEAR(q.y(), 0, 1e-12);
  EXPECT_NEAR(q.x(), 0.5, 1e-12);
  EXPECT_TRUE(closestPointOnTriangle({1, 1, 1}, a, a, a).isApprox(a));
}

TEST(PointMeshDistance, MatchesBruteForceOnSmallMeshes) {
  TriangleMesh meshes[] = {makeIcosphere(1.0, 2), makeTorus(1.0, 0.3, 24, 12), makeBox({-1, -0.5, 0}, {1, 0.5, 0.2})};
  Rng rng(3);
  for (const TriangleMesh& mesh : meshes) {
    PointMeshDistance bvh(mesh);
    for (int i = 0; i < 2000; ++i) {
      // Points near the surface and far from it, inside and outside.
      Vector3d p = Vector3d(rng.uniformDouble(), rng.uniformDouble(), rng.uniformDouble()) * 6 - Vector3d::Constant(3);
      if (i % 2) p *= 0.4;
      ClosestPoint fast = bvh.closest(p), reference = closestPointBruteForce(mesh, p);
      ASSERT_TRUE(fast.valid());
      EXPECT_NEAR(fast.distance, reference.distance, 1e-12) << i;
      EXPECT_NEAR((fast.point - p).norm(), fast.distance, 1e-12);
    }
  }
}

TEST(PointMeshDistance, DistanceToASphereIsTheRadiusDifference) {
  // An icosphere's vertices lie on the sphere, its faces inside it: from a
  // point at radius s > R the distance is at least s - R and at most s - r,
  // r the distance of the nearest face plane from the centre.
  const double R = 1.0;
  TriangleMesh sphere = makeIcosphere(R, 4);
  double inradius = R;
  for (const auto& t : sphere.triangles) {
    Vector3d a = sphere.positions[t[0]].cast<double>(), b = sphere.positions[t[1]].cast<double>(),
             c = sphere.positions[t[2]].cast<double>();
    inradius = std::min(inradius, std::abs(a.dot((b - a).cross(c - a).normalized())));
  }
  PointMeshDistance bvh(sphere);
  Rng rng(11);
  for (int i = 0; i < 500; ++i) {
    Vector3d dir(rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5);
    const double s = 1.5 + rng.uniformDouble();
    double d = bvh.closest(s * dir.normalized()).distance;
    EXPECT_GE(d, s - R - 1e-6);
    EXPECT_LE(d, s - inradius + 1e-6);
  }
}

}  // namespace
}  // namespace dome::eval
