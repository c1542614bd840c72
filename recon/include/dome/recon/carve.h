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
// each view through the masks' summed-area tables (all in / all out / mixed);
// only views mixed for a node are passed to its children, and single voxels
// are tested only in mixed leaves, only against the views still mixed there.
// The progress bar advances hierarchicalCarveSteps() times (octree levels).
Occupancy carveHierarchical(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options = {},
                            ProgressBar* progress = nullptr, CarveStats* stats = nullptr);
size_t hierarchicalCarveSteps();

// An axis-aligned box that contains the hull: the bounding box of the camera
// centres extended down to z = 0, shrunk twice to the conservative carving of
// a coarse grid. Assumes the object sits inside that box, as in a dome.
Eigen::AlignedBox3d hullBounds(const SilhouetteViews& views, const CarveOptions& options = {}, int coarseResolution = 64);

}  // namespace dome::recon
