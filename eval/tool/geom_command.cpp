// dome-eval geom: geometric error of a mesh against a ground-truth mesh.
#include "dome/cli/tool.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/mesh_check.h"
#include "dome/eval/error_coloring.h"
#include "dome/eval/geometric_error.h"
#include "dome/eval/observability.h"
#include "eval_commands.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <string>

namespace dome::eval {
namespace {

struct GeomArgs {
  cli::CommonOptions common;
  std::string reconstruction, groundTruth, rig, coloredOut, coloredGroundTruthOut;
  size_t samples = 100000;
  double density = 0, tau = 0, colorMax = 0;
  int iouResolution = 128;
};

void warnIfOpen(const TriangleMesh& mesh, const std::string& path) {
  MeshReport report = checkMesh(mesh);
  if (!report.closed())
    std::fprintf(stderr, "dome-eval geom: warning: %s is not closed (%zu boundary edges): its volume IoU is unreliable\n",
                 path.c_str(), report.boundaryEdges);
}

void printStats(const char* name, const DistanceStats& s) {
  std::printf("%-14s mean %.6g  rms %.6g  median %.6g  p95 %.6g  p99 %.6g  max %.6g  (%zu samples)\n", name, s.mean,
              s.rms, s.median, s.p95, s.p99, s.max, s.count);
}

void runGeom(const GeomArgs& args) {
  cli::applyThreads(args.common);
  TriangleMesh reconstruction = readMesh(args.reconstruction);
  TriangleMesh groundTruth = readMesh(args.groundTruth);
  GeometricErrorOptions options;
  options.reconstructionSamples =
      args.density > 0 ? sampleCountForDensity(reconstruction, args.density) : args.samples;
  options.groundTruthSamples = args.density > 0 ? sampleCountForDensity(groundTruth, args.density) : args.samples;
  options.seed = args.common.seed;
  options.tau = args.tau;
  options.iouResolution = args.iouResolution;
  options.quiet = args.common.quiet;
  if (!args.rig.empty()) options.observabilityRig = readRigFile(args.rig);
  if (options.iouResolution > 0) {
    warnIfOpen(reconstruction, args.reconstruction);
    warnIfOpen(groundTruth, args.groundTruth);
  }

  GeometricError error = computeGeometricError(reconstruction, groundTruth, options);
  const double colorMax = args.colorMax > 0 ? args.colorMax : error.tau;

  nlohmann::json json = jsonFromGeometricError(error);
  json["reconstruction"] = args.reconstruction;
  json["ground_truth"] = args.groundTruth;
  json["seed"] = args.common.seed;
  if (!args.coloredOut.empty()) {
    PointMeshDistance toGroundTruth(groundTruth);
    writePly(args.coloredOut, colorMeshByValue(reconstruction, vertexDistances(reconstruction, toGroundTruth), colorMax));
    json["colored_reconstruction"] = {{"path", args.coloredOut}, {"color_map", "viridis"}, {"range", {0.0, colorMax}}};
  }
  if (!args.coloredGroundTruthOut.empty()) {
    PointMeshDistance toReconstruction(reconstruction);
    std::vector<uint8_t> seen;
    if (options.observabilityRig) seen = observedVertices(groundTruth, *options.observabilityRig);
    writePly(args.coloredGroundTruthOut,
             colorMeshByValue(groundTruth, vertexDistances(groundTruth, toReconstruction), colorMax, seen));
    json["colored_ground_truth"] = {{"path", args.coloredGroundTruthOut}, {"color_map", "viridis"},
                                    {"range", {0.0, colorMax}}, {"unobserved_grey", !seen.empty()}};
  }

  if (args.common.json) {
    std::printf("%s\n", json.dump(2).c_str());
    return;
  }
  printStats("accuracy", error.accuracy);
  printStats("completeness", error.completeness);
  std::printf("chamfer        L1 %.6g  L2 %.6g\n", error.chamferL1, error.chamferL2);
  std::printf("hausdorff      %.6g  (95%% %.6g, 99%% %.6g)\n", error.hausdorff, error.hausdorff95, error.hausdorff99);
  std::printf("f-score        %.6f at tau %.6g  (precision %.6f, recall %.6f)\n", error.fScore, error.tau,
              error.precision, error.recall);
  std::printf("normals        consistency %.6f  signed %.6f\n", error.normalConsistency, error.normalConsistencySigned);
  if (error.volume)
    std::printf("volume IoU     %.6f  (resolution %d, cell %.6g; voxel volumes %.6g / %.6g, exact %.6g / %.6g)\n",
                error.volume->iou, error.volume->resolution, error.volume->cellSize, error.volume->volumeA,
                error.volume->volumeB, error.exactVolumeReconstruction, error.exactVolumeGroundTruth);
  if (error.observabilityMask)
    std::printf("observed       %zu of %zu ground-truth samples\n", error.groundTruthSamplesObserved,
                error.groundTruthSamples);
}

}  // namespace

void addGeomCommand(CLI::App& app) {
  auto args = std::make_shared<GeomArgs>();
  CLI::App* sub = app.add_subcommand("geom", "Geometric error of a mesh against a ground-truth mesh");
  sub->add_option("reconstruction", args->reconstruction, "Reconstructed mesh (PLY, OBJ, OFF)")->required()->check(CLI::ExistingFile);
  sub->add_option("ground_truth", args->groundTruth, "Ground-truth mesh (PLY, OBJ, OFF)")->required()->check(CLI::ExistingFile);
  sub->add_option("-n,--samples", args->samples, "Area-weighted samples on each mesh")->check(dome::cli::positive());
  sub->add_option("--density", args->density, "Samples per unit area on each mesh (overrides --samples when > 0)")
      ->check(dome::cli::nonNegative());
  sub->add_option("--tau", args->tau, "F-score threshold in mesh units (0: 0.5% of the ground truth's bounding-box diagonal)")
      ->check(dome::cli::nonNegative());
  sub->add_option("--iou-resolution", args->iouResolution, "Voxels along the longest side for volume IoU (0: skip)")
      ->check(dome::cli::nonNegative());
  sub->add_option("--rig", args->rig, "Observability mask: rig.json or capture folder; completeness and recall use only "
                                      "ground-truth samples some camera sees")->check(CLI::ExistingPath);
  sub->add_option("--colored-out", args->coloredOut, "Write the reconstruction as PLY coloured by distance to the ground truth");
  sub->add_option("--colored-gt-out", args->coloredGroundTruthOut,
                  "Write the ground truth as PLY coloured by distance to the reconstruction (unobserved vertices grey with --rig)");
  sub->add_option("--color-max", args->colorMax, "Distance at the top (yellow) of the viridis map (0: tau)")
      ->check(dome::cli::nonNegative());
  cli::addSeedOption(*sub, args->common);
  cli::addJsonOption(*sub, args->common);
  cli::addQuietOption(*sub, args->common);
  cli::addThreadsOption(*sub, args->common);
  sub->callback([args] { runGeom(*args); });
}

}  // namespace dome::eval
