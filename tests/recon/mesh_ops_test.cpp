#include "dome/recon/mesh_ops.h"

#include "dome/datasets/mesh_check.h"
#include "dome/datasets/random.h"
#include "dome/datasets/shapes.h"
#include "dome/recon/marching_cubes.h"

#include <gtest/gtest.h>

namespace dome::recon {
namespace {

double rmsDistanceToSphere(const TriangleMesh& m, const Eigen::Vector3f& c, double r) {
  double s = 0;
  for (const auto& p : m.positions) s += std::pow((p - c).norm() - r, 2);
  return std::sqrt(s / m.positions.size());
}

Occupancy genusThree(int n) {
  Occupancy occ;
  occ.grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), n);
  occ.inside.assign(occ.grid.count(), 0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d p = occ.grid.center(i, j, k);
        bool in = p.x() > 0.1 && p.x() < 0.9 && p.y() > 0.3 && p.y() < 0.7 && p.z() > 0.4 && p.z() < 0.6;
        for (double hx : {0.25, 0.5, 0.75}) in &= std::hypot(p.x() - hx, p.y() - 0.5) >= 0.08;
        occ.inside[occ.grid.index(i, j, k)] = in;
      }
  return occ;
}

TEST(Taubin, SmoothsNoiseWithoutShrinkingAndKeepsTopology) {
  TriangleMesh m = makeIcosphere(1.0, 4);
  Rng rng(1);
  for (auto& p : m.positions) p *= float(1 + 0.02 * (rng.uniformDouble() - 0.5));
  double before = rmsDistanceToSphere(m, Eigen::Vector3f::Zero(), 1.0);
  MeshReport r0 = checkMesh(m);
  taubinSmooth(m, 10);
  double after = rmsDistanceToSphere(m, Eigen::Vector3f::Zero(), 1.0);
  EXPECT_LT(after, 0.5 * before);
  MeshReport r1 = checkMesh(m);
  EXPECT_TRUE(r1.watertight()) << r1.summary();
  EXPECT_NEAR(r1.signedVolume, r0.signedVolume, 0.02 * r0.signedVolume);  // no shrinkage to speak of
}

TEST(Decimate, ReachesTheTargetAndStaysWatertight) {
  TriangleMesh m = makeIcosphere(1.0, 5);  // 20480 faces
  DecimateStats stats;
  TriangleMesh d = decimate(m, 1000, &stats);
  MeshReport r = checkMesh(d);
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_LE(d.triangleCount(), 1000u);
  EXPECT_GE(d.triangleCount(), 990u);
  EXPECT_EQ(r.genus, 0);
  EXPECT_LT(rmsDistanceToSphere(d, Eigen::Vector3f::Zero(), 1.0), 0.01);
  EXPECT_GT(stats.collapses, 0u);
}

TEST(Decimate, KeepsGenusOfMarchingCubesMeshes) {
  TriangleMesh m = marchingCubes(genusThree(40), nullptr);
  taubinSmooth(m, 5);
  MeshReport r0 = checkMesh(m);
  ASSERT_TRUE(r0.watertight()) << r0.summary();
  ASSERT_EQ(r0.genus, 3);
  for (size_t target : {size_t(2000), size_t(300), size_t(10)}) {
    TriangleMesh d = decimate(m, target);
    MeshReport r = checkMesh(d);
    EXPECT_TRUE(r.watertight()) << target << ": " << r.summary();
    EXPECT_EQ(r.genus, 3) << target;
    if (target >= 300) {
      EXPECT_LE(d.triangleCount(), target);
    }
  }
}

TEST(Decimate, DecimatingToATetrahedronStops) {
  TriangleMesh m = makeIcosphere(1.0, 1);
  TriangleMesh d = decimate(m, 0);
  MeshReport r = checkMesh(d);
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_GE(d.triangleCount(), 4u);
}

}  // namespace
}  // namespace dome::recon
