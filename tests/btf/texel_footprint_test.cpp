#include "dome/btf/texel_footprint.h"

#include "dome/datasets/error.h"
#include "dome/datasets/shapes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dome::btf {
namespace {

// A square of side `side` centred on the z axis at height z, facing +z, as
// n x n quads.
TriangleMesh square(double side, double z, int n) {
  TriangleMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.emplace_back(float(side * (double(i) / n - 0.5)), float(side * (double(j) / n - 0.5)), float(z));
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

Camera lookingAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double focal, int id) {
  Camera c;
  c.id = id;
  c.width = 640, c.height = 480;
  c.K << focal, 0, 319.5, 0, focal, 239.5, 0, 0, 1;
  c.R = lookAtRotation(eye, target, Eigen::Vector3d::UnitY());
  c.t = -c.R * eye;
  return c;
}

// Depth is linear over a plane, so when every camera sees every face the
// area-weighted mean of depth / focal is the depth of the plane's centre
// over the focal, averaged over the cameras.
TEST(TexelFootprint, PlaneSeenByKnownCameras) {
  const TriangleMesh plane = square(0.2, 0, 16);
  Rig rig;
  rig.cameras.push_back(lookingAt({0, 0, 0.5}, {0, 0, 0}, 600, 0));
  rig.cameras.push_back(lookingAt({0.3, -0.2, 0.6}, {0, 0, 0}, 900, 1));
  rig.cameras.push_back(lookingAt({0.1, 0.4, 0.5}, {0.02, 0.03, 0}, 750, 2));  // axis not through the centre
  double expected = 0;
  for (const Camera& c : rig.cameras) expected += cameraFromWorld(c, Eigen::Vector3d::Zero()).z() / c.K(0, 0);
  expected /= 3;
  // Cameras that see nothing: one under the plane (back faces), one looking away.
  rig.cameras.push_back(lookingAt({0, 0, -0.5}, {0, 0, 0}, 600, 3));
  rig.cameras.push_back(lookingAt({0, 0, 0.5}, {0, 0, 1}, 600, 4));
  const RigFootprint f = rigFootprint(plane, rig);
  EXPECT_NEAR(f.texelSize, expected, 1e-9 * expected);
  EXPECT_EQ(f.seenFaces, int(plane.triangleCount()));
  EXPECT_NEAR(f.seenArea, 0.04, 1e-8);
  EXPECT_NEAR(f.meanCamerasPerFace, 3.0, 1e-12);
}

// One camera at distance D from the centre of a sphere of radius r sees the
// cap z > r^2 / D (z along the axis towards the camera); area on a sphere is
// uniform in z, so the mean depth D - z is D - (r + r^2 / D) / 2.
TEST(TexelFootprint, SphereSeenByOneCamera) {
  const double r = 0.1, D = 0.8, focal = 700;
  const TriangleMesh sphere = makeIcosphere(r, 5);
  Rig rig;
  rig.cameras.push_back(lookingAt(D * Eigen::Vector3d(0.36, 0.48, 0.8), {0, 0, 0}, focal, 7));
  const RigFootprint f = rigFootprint(sphere, rig);
  const double expected = (D - (r + r * r / D) / 2) / focal;
  EXPECT_NEAR(f.texelSize, expected, 1e-3 * expected);
  // The seen cap's area, 2 pi r (r - r^2 / D), to the tessellation's accuracy.
  EXPECT_NEAR(f.seenArea, 2 * M_PI * r * (r - r * r / D), 1e-2 * f.seenArea);
}

// A face hidden behind another part of the hull does not count: a square
// under a larger one, seen from above, is hidden entirely.
TEST(TexelFootprint, OccludedFacesAreLeftOut) {
  TriangleMesh mesh = square(0.2, 0.1, 8);
  const TriangleMesh lower = square(0.1, 0, 8);
  const int first = int(mesh.positions.size());
  mesh.positions.insert(mesh.positions.end(), lower.positions.begin(), lower.positions.end());
  for (const Eigen::Vector3i& t : lower.triangles) mesh.triangles.push_back(t + Eigen::Vector3i::Constant(first));
  Rig rig;
  rig.cameras.push_back(lookingAt({0, 0, 0.6}, {0, 0, 0}, 800, 0));
  const RigFootprint f = rigFootprint(mesh, rig);
  EXPECT_NEAR(f.texelSize, 0.5 / 800, 1e-9);
  EXPECT_EQ(f.seenFaces, 128);
  EXPECT_NEAR(f.totalArea, 0.05, 1e-8);
}

TEST(TexelFootprint, NothingSeenIsRefused) {
  Rig rig;
  rig.cameras.push_back(lookingAt({0, 0, -0.5}, {0, 0, 0}, 600, 0));
  EXPECT_THROW(rigFootprint(square(0.2, 0, 4), rig), InputError);
  EXPECT_THROW(rigFootprint(TriangleMesh{}, rig), InputError);
  EXPECT_THROW(rigFootprint(square(0.2, 0, 4), Rig{}), InputError);
}

}  // namespace
}  // namespace dome::btf
