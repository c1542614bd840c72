#include "dome/recon/carve.h"

#include "dome/datasets/error.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdint>

namespace dome::recon {

namespace {

Eigen::AlignedBox3d voxelCube(const VoxelGrid& g, int i, int j, int k) {
  Eigen::Vector3d lo = g.origin + Eigen::Vector3d(i, j, k) * g.voxelSize;
  return {lo, lo + Eigen::Vector3d::Constant(g.voxelSize)};
}

// One voxel against a list of views: inside when at most `tolerance` reject it
// (counting `rejected` views already known to).
template <typename ViewList>
bool voxelInside(const SilhouetteViews& views, const VoxelGrid& g, int i, int j, int k, const ViewList& list,
                 size_t count, int rejected, const CarveOptions& options) {
  if (options.conservative) {
    Eigen::AlignedBox3d cube = voxelCube(g, i, j, k);
    for (size_t n = 0; n < count; ++n)
      if (!views.footprintInside(list[n], cube) && ++rejected > options.tolerance) return false;
  } else {
    Eigen::Vector3d c = g.center(i, j, k);
    for (size_t n = 0; n < count; ++n)
      if (!views.inside(list[n], c) && ++rejected > options.tolerance) return false;
  }
  return true;
}

struct AllViews {
  size_t operator[](size_t n) const { return n; }
};

void checkGrid(const SilhouetteViews& views, const VoxelGrid& grid) {
  if (grid.dims.minCoeff() < 1) throw InputError("voxel grid has no voxels");
  if (views.size() > 65535) throw InputError("more than 65535 views");
}

constexpr int kTopSize = 32;  // top-level octree nodes, the unit of parallel work
constexpr int kLeafSize = 4;  // nodes this small test their voxels directly

struct Carver {
  const SilhouetteViews& views;
  const VoxelGrid& grid;
  const CarveOptions& options;
  Occupancy& out;
  size_t nodeTests = 0, voxelTests = 0;
  std::vector<std::vector<uint16_t>> levels;  // view lists, one buffer per depth

  void fill(const int lo[3], const int hi[3], uint8_t value) {
    for (int k = lo[2]; k < hi[2]; ++k)
      for (int j = lo[1]; j < hi[1]; ++j) {
        uint8_t* row = &out.inside[grid.index(0, j, k)];
        std::fill(row + lo[0], row + hi[0], value);
      }
  }

  void node(const int lo[3], const int hi[3], const uint16_t* list, size_t count, int rejected, int depth) {
    const double h = grid.voxelSize;
    Eigen::AlignedBox3d centers(grid.center(lo[0], lo[1], lo[2]), grid.center(hi[0] - 1, hi[1] - 1, hi[2] - 1));
    Eigen::AlignedBox3d cubes(grid.origin + Eigen::Vector3d(lo[0], lo[1], lo[2]) * h,
                              grid.origin + Eigen::Vector3d(hi[0], hi[1], hi[2]) * h);
    std::vector<uint16_t>& mixed = levels.at(depth);
    mixed.clear();
    for (size_t n = 0; n < count; ++n) {
      size_t v = list[n];
      Coverage c = options.conservative ? views.classifyFootprints(v, centers, cubes) : views.classifyCenters(v, centers);
      ++nodeTests;
      if (c == Coverage::Outside) {
        if (++rejected > options.tolerance) return fill(lo, hi, 0);
      } else if (c == Coverage::Mixed) {
        mixed.push_back(uint16_t(v));
      }
    }
    if (mixed.empty()) return fill(lo, hi, 1);
    int extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    if (extent <= kLeafSize) {
      // Neighbouring voxels tend to be rejected by the same view: move the
      // last rejecting view to the front (the verdict does not depend on order).
      for (int k = lo[2]; k < hi[2]; ++k)
        for (int j = lo[1]; j < hi[1]; ++j)
          for (int i = lo[0]; i < hi[0]; ++i) {
            int count = rejected;
            bool inside = true;
            if (options.conservative) {
              Eigen::AlignedBox3d cube = voxelCube(grid, i, j, k);
              for (size_t n = 0; n < mixed.size(); ++n) {
                ++voxelTests;
                if (!views.footprintInside(mixed[n], cube) && ++count > options.tolerance) {
                  std::swap(mixed[0], mixed[n]);
                  inside = false;
                  break;
                }
              }
            } else {
              const Eigen::Vector3d c = grid.center(i, j, k);
              for (size_t n = 0; n < mixed.size(); ++n) {
                ++voxelTests;
                if (!views.inside(mixed[n], c) && ++count > options.tolerance) {
                  std::swap(mixed[0], mixed[n]);
                  inside = false;
                  break;
                }
              }
            }
            out.inside[grid.index(i, j, k)] = inside;
          }
      return;
    }
    int mid[3];
    for (int a = 0; a < 3; ++a) mid[a] = hi[a] - lo[a] > 1 ? lo[a] + (hi[a] - lo[a] + 1) / 2 : hi[a];
    // Children write the next depth's buffer, so `mixed` stays valid for all eight.
    for (int c = 0; c < 8; ++c) {
      int clo[3], chi[3];
      bool empty = false;
      for (int a = 0; a < 3; ++a) {
        bool upper = (c >> a) & 1;
        clo[a] = upper ? mid[a] : lo[a];
        chi[a] = upper ? hi[a] : mid[a];
        empty |= clo[a] >= chi[a];
      }
      if (!empty) node(clo, chi, mixed.data(), mixed.size(), rejected, depth + 1);
    }
  }
};

}  // namespace

Occupancy carvePerVoxel(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options,
                        ProgressBar* progress) {
  checkGrid(views, grid);
  Occupancy out{grid, std::vector<uint8_t>(grid.count(), 0)};
  const int rows = grid.dims.y() * grid.dims.z();
#pragma omp parallel for schedule(dynamic, 16)
  for (int row = 0; row < rows; ++row) {
    int j = row % grid.dims.y(), k = row / grid.dims.y();
    for (int i = 0; i < grid.dims.x(); ++i)
      out.inside[grid.index(i, j, k)] = voxelInside(views, grid, i, j, k, AllViews{}, views.size(), 0, options);
    if (j == grid.dims.y() - 1) advance(progress);
  }
  return out;
}

Occupancy carveHierarchical(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options,
                            ProgressBar* progress, CarveStats* stats) {
  auto start = std::chrono::steady_clock::now();
  checkGrid(views, grid);
  Occupancy out{grid, std::vector<uint8_t>(grid.count(), 0)};
  const int bx = (grid.dims.x() + kTopSize - 1) / kTopSize, by = (grid.dims.y() + kTopSize - 1) / kTopSize,
            bz = (grid.dims.z() + kTopSize - 1) / kTopSize;
  const int blocks = bx * by * bz;
  std::vector<uint16_t> all(views.size());
  for (size_t v = 0; v < views.size(); ++v) all[v] = uint16_t(v);
  size_t nodeTests = 0, voxelTests = 0;
#pragma omp parallel reduction(+ : nodeTests, voxelTests)
  {
    Carver carver{views, grid, options, out, 0, 0, {}};
    carver.levels.resize(32);  // octree depth never exceeds log2(kTopSize) + 1
#pragma omp for schedule(dynamic, 1)
    for (int b = 0; b < blocks; ++b) {
      int idx[3] = {b % bx, (b / bx) % by, b / (bx * by)};
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a) lo[a] = idx[a] * kTopSize, hi[a] = std::min(lo[a] + kTopSize, grid.dims[a]);
      carver.node(lo, hi, all.data(), all.size(), 0, 0);
      advance(progress);
    }
    nodeTests += carver.nodeTests;
    voxelTests += carver.voxelTests;
  }
  if (stats) {
    stats->nodeViewTests = nodeTests;
    stats->voxelViewTests = voxelTests;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return out;
}

Eigen::AlignedBox3d hullBounds(const SilhouetteViews& views, const CarveOptions& options, int coarseResolution) {
  if (views.size() == 0) throw InputError("no views to bound the hull");
  Eigen::AlignedBox3d box;
  for (size_t v = 0; v < views.size(); ++v) box.extend(views.camera(v).center());
  box.min().z() = 0.0;  // the object rests on z = 0, below the cameras
  if (!(box.max().z() > box.min().z())) throw InputError("the cameras are not above z = 0: give the grid box");
  CarveOptions conservative = options;
  conservative.conservative = true;
  for (int pass = 0; pass < 2; ++pass) {
    VoxelGrid grid = gridForBox(box, coarseResolution);
    Occupancy occ = carveHierarchical(views, grid, conservative);
    Eigen::AlignedBox3d kept;
    for (int k = 0; k < grid.dims.z(); ++k)
      for (int j = 0; j < grid.dims.y(); ++j)
        for (int i = 0; i < grid.dims.x(); ++i)
          if (occ.at(i, j, k)) {
            Eigen::Vector3d lo = grid.origin + Eigen::Vector3d(i, j, k) * grid.voxelSize;
            kept.extend(lo);
            kept.extend(lo + Eigen::Vector3d::Constant(grid.voxelSize));
          }
    if (kept.isEmpty()) throw InputError("the silhouettes have no common point: the hull is empty");
    // One coarse voxel of slack on every side, but never beyond the previous box.
    kept.min() -= Eigen::Vector3d::Constant(grid.voxelSize);
    kept.max() += Eigen::Vector3d::Constant(grid.voxelSize);
    box = kept.intersection(box);
  }
  return box;
}

}  // namespace dome::recon
