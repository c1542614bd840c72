// Volume intersection over union of two closed meshes by voxelisation: each
// cell centre of a regular grid is classified inside or outside each mesh by
// ray parity along x, y and z (inside when at least two of the three agree,
// which survives a ray grazing an edge or a small hole), then
// IoU = |A and B| / |A or B| over the cells.
#pragma once
#include "dome/datasets/mesh.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace dome::eval {

struct VoxelGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // corner of cell (0, 0, 0)
  double cellSize = 0;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<uint8_t> inside;  // x fastest, then y, then z

  size_t index(int x, int y, int z) const { return (size_t(z) * size_t(dims.y()) + size_t(y)) * size_t(dims.x()) + size_t(x); }
  Eigen::Vector3d cellCenter(int x, int y, int z) const {
    return origin + cellSize * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
  }
  size_t cellCount() const { return size_t(dims.x()) * size_t(dims.y()) * size_t(dims.z()); }
};

// A grid covering `box` whose longest side has `resolution` cells (cubic
// cells, centred on the box).
VoxelGrid makeVoxelGrid(const Eigen::AlignedBox3d& box, int resolution);
// Fill grid.inside for a closed mesh.
void voxelizeInside(const TriangleMesh& mesh, VoxelGrid& grid);

struct VolumeIou {
  int resolution = 0;            // cells along the longest side of the union's bounding box
  double cellSize = 0;
  double iou = 0;
  double intersectionVolume = 0, unionVolume = 0;
  double volumeA = 0, volumeB = 0;  // voxel estimates (compare with the meshes' exact volumes)
};

VolumeIou computeVolumeIou(const TriangleMesh& a, const TriangleMesh& b, int resolution);

}  // namespace dome::eval
