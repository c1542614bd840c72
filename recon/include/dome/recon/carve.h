// Volume carving on the CPU. The hull: a voxel is inside when its centre
// projects inside every silhouette (a point behind a camera is outside that
// view). Conservative mode carves a voxel only when its whole footprint (the
// pixel rectangle around its projected cube) is outside; with tolerance k a
// voxel survives when at most k views reject it.
#pragma once
#include "dome/datasets/progress.h"
#include "dome/recon/silhouette_views.h"
#include "dome/recon/voxel_grid.h"

namespace dome::recon {

struct CarveOptions {
  bool conservative = false;
  int tolerance = 0;  // k of k-of-N
};

// A side output of the hierarchical carver for refining marching-cubes
// vertices: per cell of 4^3 voxels (cells aligned to voxel (0, 0, 0), x
// fastest), a set of views that contains every view rejecting some voxel
// centre of the cell; every view outside the set accepts all of them. It is
// what the octree learnt anyway: the views still mixed for the node that
// settled the cell (a leaf, or a node carved away, plus the view that carved
// it), so the mesher need not classify them again. Only for tolerance 0
// (empty otherwise). Any superset would do: the mesh does not depend on it.
struct CarveViewSets {
  static constexpr int kCell = 4;
  static constexpr uint32_t kNone = ~0u;  // every view accepts every centre of the cell
  Eigen::Vector3i cells = Eigen::Vector3i::Zero();  // ceil(dims / 4)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();   // of the grid carved
  size_t views = 0;
  int words = 0;                         // 64-bit words per set (bit v: view v)
  std::vector<uint32_t> cellSet;         // per cell: set id (block << 12 | node) or kNone
  std::vector<std::vector<uint64_t>> blocks;  // the octree's nodes in blocks, `words` per node
  bool empty() const { return cellSet.empty(); }
  uint32_t setOfVoxel(int i, int j, int k) const {
    return cellSet[(size_t(k >> 2) * cells.y() + (j >> 2)) * cells.x() + (i >> 2)];
  }
  const uint64_t* set(uint32_t id) const { return &blocks[id >> 12][size_t(id & 4095u) * words]; }
};

struct CarveStats {
  size_t nodeViewTests = 0;   // box-against-view classifications
  size_t voxelViewTests = 0;  // per-voxel projections
  double seconds = 0;
};

// The definition itself: every voxel against each view until enough reject
// it (OpenMP over rows). The baseline for benchmarks and tests.
Occupancy carvePerVoxel(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options = {},
                        ProgressBar* progress = nullptr);

// The same occupancy, voxel for voxel, by classifying octree nodes against
// each view through the masks' min/max pyramids (all in / all out / mixed);
// only views mixed for a node are passed to its children, and single voxels
// are tested only in mixed leaves, only against the views still mixed there.
// The progress bar advances hierarchicalCarveSteps() times (octree levels).
// With `viewSets`, also that side output (the octree's views per cell).
Occupancy carveHierarchical(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options = {},
                            ProgressBar* progress = nullptr, CarveStats* stats = nullptr,
                            CarveViewSets* viewSets = nullptr);
size_t hierarchicalCarveSteps();

// An axis-aligned box that contains the hull: the bounding box of the camera
// centres extended down to z = 0, shrunk twice to the conservative carving of
// a coarse grid. Assumes the object sits inside that box, as in a dome.
Eigen::AlignedBox3d hullBounds(const SilhouetteViews& views, const CarveOptions& options = {}, int coarseResolution = 64);

}  // namespace dome::recon
