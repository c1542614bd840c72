#include "dome/eval/volume_iou.h"

#include "dome/datasets/error.h"
#include "dome/datasets/ray_caster.h"

#include <algorithm>
#include <cmath>

namespace dome::eval {

VoxelGrid makeVoxelGrid(const Eigen::AlignedBox3d& box, int resolution) {
  if (resolution < 1) throw InputError("voxel resolution must be at least 1");
  VoxelGrid grid;
  const Eigen::Vector3d extent = box.sizes();
  grid.cellSize = extent.maxCoeff() / resolution;
  if (!(grid.cellSize > 0)) throw InputError("cannot voxelise an empty or flat bounding box");
  for (int k = 0; k < 3; ++k) grid.dims[k] = std::max(1, int(std::ceil(extent[k] / grid.cellSize - 1e-9)));
  grid.origin = box.center() - 0.5 * grid.cellSize * grid.dims.cast<double>();
  grid.inside.assign(grid.cellCount(), 0);
  return grid;
}

void voxelizeInside(const TriangleMesh& mesh, VoxelGrid& grid) {
  RayCaster caster(mesh);
  const float h = float(grid.cellSize);
  std::vector<uint8_t> votes(grid.cellCount(), 0);
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int n = grid.dims[axis];
    Eigen::Vector3f direction = Eigen::Vector3f::Zero();
    direction[axis] = 1.f;
#pragma omp parallel for schedule(dynamic, 16)
    for (long long row = 0; row < (long long)grid.dims[u] * grid.dims[v]; ++row) {
      Eigen::Vector3i cell;
      cell[u] = int(row % grid.dims[u]);
      cell[v] = int(row / grid.dims[u]);
      cell[axis] = 0;
      // Start one cell before the grid, so t of cell i's centre is (i + 1.5) h.
      Eigen::Vector3f origin = grid.cellCenter(cell.x(), cell.y(), cell.z()).cast<float>();
      origin[axis] = float(grid.origin[axis]) - h;
      std::vector<float> hits;
      float tNear = 0.f;
      for (;;) {
        RayHit hit = caster.intersect(origin, direction, tNear);
        if (!hit.valid()) break;
        hits.push_back(hit.t);
        // Step past this surface; surfaces closer than 1e-4 cells merge.
        tNear = hit.t + 1e-4f * h;
      }
      size_t crossed = 0;
      for (int i = 0; i < n; ++i) {
        const float t = (float(i) + 1.5f) * h;
        while (crossed < hits.size() && hits[crossed] < t) ++crossed;
        cell[axis] = i;
        if (crossed % 2 == 1) ++votes[grid.index(cell.x(), cell.y(), cell.z())];
      }
    }
  }
  for (size_t i = 0; i < votes.size(); ++i) grid.inside[i] = votes[i] >= 2;
}

VolumeIou computeVolumeIou(const TriangleMesh& a, const TriangleMesh& b, int resolution) {
  Eigen::AlignedBox3d box = boundingBox(a).cast<double>();
  box.extend(boundingBox(b).cast<double>());
  VoxelGrid gridA = makeVoxelGrid(box, resolution), gridB = gridA;
  voxelizeInside(a, gridA);
  voxelizeInside(b, gridB);
  size_t inA = 0, inB = 0, both = 0, either = 0;
  for (size_t i = 0; i < gridA.inside.size(); ++i) {
    inA += gridA.inside[i];
    inB += gridB.inside[i];
    both += gridA.inside[i] & gridB.inside[i];
    either += gridA.inside[i] | gridB.inside[i];
  }
  const double cell = std::pow(gridA.cellSize, 3);
  VolumeIou result;
  result.resolution = resolution;
  result.cellSize = gridA.cellSize;
  result.volumeA = double(inA) * cell;
  result.volumeB = double(inB) * cell;
  result.intersectionVolume = double(both) * cell;
  result.unionVolume = double(either) * cell;
  result.iou = either > 0 ? double(both) / double(either) : std::nan("");  // both empty: undefined
  return result;
}

}  // namespace dome::eval
