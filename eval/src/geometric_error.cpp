#include "dome/eval/geometric_error.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "dome/eval/observability.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dome::eval {

double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::nan("");
  // The small offset keeps q n that is an integer up to rounding (0.07 * 100 = 7.000000000000001) at that integer.
  size_t rank = size_t(std::ceil(std::clamp(q, 0.0, 1.0) * double(sorted.size()) - 1e-9));
  return sorted[std::clamp<size_t>(rank, 1, sorted.size()) - 1];
}

DistanceStats distanceStats(std::vector<double> distances) {
  DistanceStats stats;
  stats.count = distances.size();
  if (distances.empty()) return stats;
  std::sort(distances.begin(), distances.end());
  double sum = 0, squares = 0;
  for (double d : distances) sum += d, squares += d * d;  // sorted order: reproducible sums
  stats.mean = sum / double(distances.size());
  stats.rms = std::sqrt(squares / double(distances.size()));
  stats.median = percentile(distances, 0.5);
  stats.p95 = percentile(distances, 0.95);
  stats.p99 = percentile(distances, 0.99);
  stats.max = distances.back();
  return stats;
}

DirectedDistances directedDistances(const SurfaceSamples& samples, const PointMeshDistance& target,
                                    ProgressBar* progress) {
  DirectedDistances out;
  out.distances.resize(samples.size());
  out.normalDots.resize(samples.size());
#pragma omp parallel for schedule(dynamic, 1024)
  for (long long i = 0; i < (long long)samples.size(); ++i) {
    ClosestPoint c = target.closest(samples.positions[size_t(i)]);
    out.distances[size_t(i)] = c.distance;
    out.normalDots[size_t(i)] = samples.normals[size_t(i)].dot(triangleNormal(target.mesh(), c.triangle));
    if ((i & 1023) == 1023) advance(progress, 1024);
  }
  advance(progress, samples.size() % 1024);
  return out;
}

double defaultTau(const TriangleMesh& groundTruth) {
  return 0.005 * double(boundingBox(groundTruth).diagonal().norm());
}

namespace {

double exactVolume(const TriangleMesh& mesh) {
  double volume = 0;
  for (const Eigen::Vector3i& t : mesh.triangles)
    volume += mesh.positions[size_t(t[0])].cast<double>().dot(
        mesh.positions[size_t(t[1])].cast<double>().cross(mesh.positions[size_t(t[2])].cast<double>()));
  return volume / 6.0;
}

double fractionBelow(const std::vector<double>& values, double tau) {
  if (values.empty()) return std::nan("");
  size_t below = size_t(std::count_if(values.begin(), values.end(), [tau](double d) { return d < tau; }));
  return double(below) / double(values.size());
}

double mean(const std::vector<double>& values) {
  return values.empty() ? std::nan("") : std::accumulate(values.begin(), values.end(), 0.0) / double(values.size());
}

}  // namespace

GeometricError computeGeometricError(const TriangleMesh& reconstruction, const TriangleMesh& groundTruth,
                                     const GeometricErrorOptions& options) {
  if (reconstruction.triangles.empty()) throw InputError("the reconstruction has no triangles");
  if (groundTruth.triangles.empty()) throw InputError("the ground truth has no triangles");
  GeometricError error;
  error.tau = options.tau > 0 ? options.tau : defaultTau(groundTruth);

  // Two independent sample streams of the one seed.
  SurfaceSamples recSamples = sampleSurface(reconstruction, options.reconstructionSamples, hashSeed(options.seed, 1));
  SurfaceSamples gtSamples = sampleSurface(groundTruth, options.groundTruthSamples, hashSeed(options.seed, 2));
  PointMeshDistance toGroundTruth(groundTruth), toReconstruction(reconstruction);

  error.groundTruthSamples = gtSamples.size();
  if (options.observabilityRig) {
    ProgressBar bar("observability", gtSamples.size(), options.quiet);
    RayCaster occluders(groundTruth);
    std::vector<uint8_t> seen =
        observedByRig(*options.observabilityRig, occluders, gtSamples.positions, gtSamples.normals, &bar);
    SurfaceSamples kept;
    for (size_t i = 0; i < gtSamples.size(); ++i) {
      if (!seen[i]) continue;
      kept.positions.push_back(gtSamples.positions[i]);
      kept.normals.push_back(gtSamples.normals[i]);
      kept.triangles.push_back(gtSamples.triangles[i]);
    }
    if (kept.size() == 0) throw InputError("no ground-truth sample is seen by any camera of the rig");
    gtSamples = std::move(kept);
    error.observabilityMask = true;
  }
  error.groundTruthSamplesObserved = gtSamples.size();

  DirectedDistances accuracy, completeness;
  {
    ProgressBar bar("distances", recSamples.size() + gtSamples.size(), options.quiet);
    accuracy = directedDistances(recSamples, toGroundTruth, &bar);
    completeness = directedDistances(gtSamples, toReconstruction, &bar);
  }
  error.accuracy = distanceStats(accuracy.distances);
  error.completeness = distanceStats(completeness.distances);

  error.chamferL1 = 0.5 * (error.accuracy.mean + error.completeness.mean);
  error.chamferL2 = error.accuracy.rms * error.accuracy.rms + error.completeness.rms * error.completeness.rms;
  error.hausdorff = std::max(error.accuracy.max, error.completeness.max);
  error.hausdorff95 = std::max(error.accuracy.p95, error.completeness.p95);
  error.hausdorff99 = std::max(error.accuracy.p99, error.completeness.p99);

  error.precision = fractionBelow(accuracy.distances, error.tau);
  error.recall = fractionBelow(completeness.distances, error.tau);
  error.fScore = error.precision + error.recall > 0
                     ? 2 * error.precision * error.recall / (error.precision + error.recall)
                     : 0.0;

  std::vector<double> absAccuracy(accuracy.normalDots), absCompleteness(completeness.normalDots);
  for (double& d : absAccuracy) d = std::abs(d);
  for (double& d : absCompleteness) d = std::abs(d);
  error.normalConsistency = 0.5 * (mean(absAccuracy) + mean(absCompleteness));
  error.normalConsistencySigned = 0.5 * (mean(accuracy.normalDots) + mean(completeness.normalDots));

  error.exactVolumeReconstruction = exactVolume(reconstruction);
  error.exactVolumeGroundTruth = exactVolume(groundTruth);
  if (options.iouResolution > 0)
    error.volume = computeVolumeIou(reconstruction, groundTruth, options.iouResolution);
  return error;
}

namespace {

nlohmann::json jsonFromStats(const DistanceStats& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"rms", s.rms}, {"median", s.median},
          {"p95", s.p95},     {"p99", s.p99},   {"max", s.max}};
}

}  // namespace

nlohmann::json jsonFromGeometricError(const GeometricError& e) {
  nlohmann::json json = {
      {"accuracy", jsonFromStats(e.accuracy)},
      {"completeness", jsonFromStats(e.completeness)},
      {"chamfer_l1", e.chamferL1},
      {"chamfer_l2", e.chamferL2},
      {"hausdorff", e.hausdorff},
      {"hausdorff_95", e.hausdorff95},
      {"hausdorff_99", e.hausdorff99},
      {"tau", e.tau},
      {"precision", e.precision},
      {"recall", e.recall},
      {"f_score", e.fScore},
      {"normal_consistency", e.normalConsistency},
      {"normal_consistency_signed", e.normalConsistencySigned},
      {"exact_volume_reconstruction", e.exactVolumeReconstruction},
      {"exact_volume_ground_truth", e.exactVolumeGroundTruth},
      {"ground_truth_samples", e.groundTruthSamples},
      {"ground_truth_samples_observed", e.groundTruthSamplesObserved},
      {"observability_mask", e.observabilityMask},
  };
  if (e.volume) {
    json["volume_iou"] = {{"iou", e.volume->iou},
                          {"resolution", e.volume->resolution},
                          {"cell_size", e.volume->cellSize},
                          {"intersection_volume", e.volume->intersectionVolume},
                          {"union_volume", e.volume->unionVolume},
                          {"voxel_volume_reconstruction", e.volume->volumeA},
                          {"voxel_volume_ground_truth", e.volume->volumeB}};
  }
  return json;
}

}  // namespace dome::eval
