#include "dome/eval/volume_iou.h"

#include "dome/datasets/error.h"
#include "dome/datasets/shapes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dome::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(VoxelGrid, CoversTheBoxWithCubicCells) {
  Eigen::AlignedBox3d box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, 0.5));
  VoxelGrid grid = makeVoxelGrid(box, 40);
  EXPECT_DOUBLE_EQ(grid.cellSize, 0.05);
  EXPECT_EQ(grid.dims, Eigen::Vector3i(40, 20, 10));
  EXPECT_TRUE(grid.origin.isApprox(Eigen::Vector3d::Zero()) || grid.origin.norm() < 1e-12);
  EXPECT_THROW(makeVoxelGrid(box, 0), InputError);
}

TEST(VolumeIou, OverlappingBoxesAreExact) {
  // Boxes of volume 1 overlapping by half: IoU = 0.5 / 1.5. No cell centre lies on a face.
  TriangleMesh a = makeBox({0, 0, 0}, {1, 1, 1}), b = makeBox({0.5, 0, 0}, {1.5, 1, 1});
  VolumeIou v = computeVolumeIou(a, b, 30);
  EXPECT_NEAR(v.iou, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(v.volumeA, 1.0, 1e-9);
  EXPECT_NEAR(v.intersectionVolume, 0.5, 1e-9);
  EXPECT_NEAR(v.unionVolume, 1.5, 1e-9);
}

TEST(VolumeIou, OverlappingSpheresMatchTheLensVolume) {
  // Spheres of radius r with centres d apart intersect in a lens of volume
  // pi (4r + d)(2r - d)^2 / 12. Icospheres of 5120 faces lose 0.2% of the
  // ball's volume; the voxel estimate at 96 cells adds well under 1%.
  const double r = 1.0, d = 1.0;
  TriangleMesh a = makeIcosphere(r, 4), b = makeIcosphere(r, 4, {d, 0, 0});
  const double lens = kPi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12;
  const double ball = 4.0 / 3.0 * kPi * r * r * r;
  const double exact = lens / (2 * ball - lens);
  VolumeIou v = computeVolumeIou(a, b, 96);
  EXPECT_NEAR(v.iou, exact, 0.01 * exact);
  EXPECT_NEAR(v.volumeA, ball, 0.01 * ball);
  EXPECT_NEAR(v.intersectionVolume, lens, 0.02 * lens);
}

TEST(VolumeIou, DisjointAndIdentical) {
  TriangleMesh a = makeIcosphere(1.0, 2), b = makeIcosphere(1.0, 2, {3, 0, 0});
  EXPECT_EQ(computeVolumeIou(a, b, 32).iou, 0.0);
  EXPECT_EQ(computeVolumeIou(a, a, 32).iou, 1.0);
}

TEST(VoxelizeInside, TorusHoleIsOutside) {
  TriangleMesh torus = makeTorus(1.0, 0.3, 32, 16);
  Eigen::AlignedBox3d box = boundingBox(torus).cast<double>();
  VoxelGrid grid = makeVoxelGrid(box, 65);  // odd: a cell centre at the torus' centre
  voxelizeInside(torus, grid);
  auto insideAt = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3i c = ((p - grid.origin) / grid.cellSize).array().floor().cast<int>();
    return grid.inside[grid.index(c.x(), c.y(), c.z())] != 0;
  };
  EXPECT_FALSE(insideAt({0, 0, 0}));
  EXPECT_TRUE(insideAt({1, 0, 0}));
  EXPECT_TRUE(insideAt({0, -1, 0.1}));
  EXPECT_FALSE(insideAt({0, -1.29, 0.25}));
}

}  // namespace
}  // namespace dome::eval
