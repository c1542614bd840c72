// Geometric error of a reconstructed mesh against a ground-truth mesh, on
// area-weighted samples of both surfaces with exact point-to-surface
// distances. Definitions (eval/README.md has them with references):
//   accuracy      d(r, GT) for reconstruction samples r
//   completeness  d(g, Rec) for ground-truth samples g (observed ones only
//                 when an observability rig is given)
//   chamferL1     (mean accuracy + mean completeness) / 2
//   chamferL2     mean accuracy^2 + mean completeness^2
//   hausdorff     max(max accuracy, max completeness); hausdorff95/99 the
//                 larger of the two directed 95th/99th percentiles
//   precision     fraction of accuracy distances < tau, recall the fraction
//                 of completeness distances < tau (Tanks and Temples), F = 2PR/(P+R)
//   normal consistency  mean |n_sample . n_closest| of each direction,
//                 averaged over the two; the signed variant without | |
//   volume IoU    voxelised (volume_iou.h)
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/progress.h"
#include "dome/eval/point_mesh_distance.h"
#include "dome/eval/surface_sampling.h"
#include "dome/eval/volume_iou.h"

#include <nlohmann/json_fwd.hpp>
#include <cstdint>
#include <optional>
#include <vector>

namespace dome::eval {

struct DistanceStats {
  size_t count = 0;
  double mean = 0, rms = 0, median = 0, p95 = 0, p99 = 0, max = 0;
};

// Nearest-rank percentile of sorted values: the ceil(q n)-th smallest (q in [0, 1]).
double percentile(const std::vector<double>& sorted, double q);
DistanceStats distanceStats(std::vector<double> distances);

// Distances from samples to a mesh, and the dot product of each sample's
// normal with the normal of the triangle its closest point lies on.
struct DirectedDistances {
  std::vector<double> distances;
  std::vector<double> normalDots;
};
DirectedDistances directedDistances(const SurfaceSamples& samples, const PointMeshDistance& target,
                                    ProgressBar* progress = nullptr);

struct GeometricErrorOptions {
  size_t reconstructionSamples = 100000;
  size_t groundTruthSamples = 100000;
  uint64_t seed = 1;
  double tau = 0;          // F-score threshold in mesh units; 0: 0.5% of the ground truth's bounding-box diagonal
  int iouResolution = 128; // cells along the longest side; 0 skips volume IoU
  std::optional<Rig> observabilityRig;  // restrict ground-truth samples to those seen by a camera
  bool quiet = true;       // progress bars on stderr when false
};

struct GeometricError {
  DistanceStats accuracy, completeness;
  double chamferL1 = 0, chamferL2 = 0;
  double hausdorff = 0, hausdorff95 = 0, hausdorff99 = 0;
  double tau = 0, precision = 0, recall = 0, fScore = 0;
  double normalConsistency = 0, normalConsistencySigned = 0;
  std::optional<VolumeIou> volume;
  double exactVolumeReconstruction = 0, exactVolumeGroundTruth = 0;  // divergence theorem
  size_t groundTruthSamples = 0, groundTruthSamplesObserved = 0;
  bool observabilityMask = false;
};

// Reconstruction samples are sampleSurface(reconstruction, n, hashSeed(seed, 1)),
// ground-truth samples sampleSurface(groundTruth, m, hashSeed(seed, 2)).
GeometricError computeGeometricError(const TriangleMesh& reconstruction, const TriangleMesh& groundTruth,
                                     const GeometricErrorOptions& options);

// The default F-score threshold for a ground-truth mesh.
double defaultTau(const TriangleMesh& groundTruth);

nlohmann::json jsonFromGeometricError(const GeometricError& error);

}  // namespace dome::eval
