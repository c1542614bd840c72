#include "dome/recon/voxel_grid.h"

#include "dome/datasets/error.h"

#include <cmath>

namespace dome::recon {

VoxelGrid gridForBox(const Eigen::AlignedBox3d& box, int resolution) {
  if (resolution < 1) throw InputError("grid resolution must be at least 1");
  Eigen::Vector3d extent = box.max() - box.min();
  if (!(extent.minCoeff() > 0) || !extent.allFinite()) throw InputError("grid box is empty or not finite");
  VoxelGrid grid;
  grid.voxelSize = extent.maxCoeff() / resolution;
  grid.origin = box.min();
  for (int a = 0; a < 3; ++a)
    grid.dims[a] = std::max(1, int(std::ceil(extent[a] / grid.voxelSize - 1e-9)));
  return grid;
}

size_t Occupancy::insideCount() const {
  size_t n = 0;
  for (uint8_t v : inside) n += v != 0;
  return n;
}

}  // namespace dome::recon
