// dome-recon: silhouettes -> visual hull (CPU or OpenGL carving) -> closed mesh.
#include "dome/cli/tool.h"
#include "dome/datasets/error.h"
#include "dome/datasets/mesh_check.h"
#include "dome/datasets/progress.h"
#include "dome/recon/carve.h"
#include "dome/recon/carve_gl.h"
#include "dome/recon/marching_cubes.h"
#include "dome/recon/mesh_ops.h"
#include "dome/recon/silhouette.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>

namespace dome::recon {
namespace {

struct Settings {
  cli::CommonOptions common;
  std::string capture;
  SilhouetteSourceOptions source;
  double threshold = -1;  // < 0: the method
  std::string thresholdMethod = "noise";
  std::string holder = "auto";
  std::string dark;
  bool noDark = false;
  std::string maskFolder, masksOut;
  int resolution = 128;
  std::vector<double> box;  // x0 y0 z0 x1 y1 z1, or empty: from the silhouettes
  std::string carver = "cpu";
  std::string glPrecision = "double";
  std::string glPlatform = "auto";
  CarveOptions carve;
  MarchingCubesOptions mc;
  int smooth = 0;
  size_t faces = 0;
  std::string out, occupancyIn, occupancyOut;
};

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

void addSilhouetteOptions(CLI::App& app, Settings& s) {
  SilhouetteSourceOptions& o = s.source;
  app.add_option("capture", s.capture, "Capture folder (rig.json and each camera's image under its own flash)")->required();
  app.add_option("--threshold-method", s.thresholdMethod,
                 "noise: keep what stands out of the backdrop's noise, measured per camera; otsu-log: Otsu's split "
                 "of the log-luminance histogram (the old default)")
      ->check(CLI::IsMember({"noise", "otsu-log"}))
      ->capture_default_str();
  app.add_option("--threshold", s.threshold, "Fixed luminance threshold (linear radiance) instead of the method; "
                                             "negative: the method")
      ->capture_default_str();
  app.add_option("--noise-grow", o.silhouette.noise.grow, "noise: boundary threshold, in backdrop sigmas above its level")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--noise-seed", o.silhouette.noise.seed,
                 "noise: a component must reach this many backdrop sigmas above the level somewhere")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--edge-fraction", o.silhouette.noise.edgeFraction,
                 "noise: a boundary pixel stays inside when it reaches this fraction of its inner neighbours' median "
                 "(0: no edge step)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--lights", o.lights.maxLights,
                 "Lights whose images each camera's silhouette combines (per pixel the brightest), own flash "
                 "first, then the nearest; 1: the own flash only; 0: all in the cone")
      ->check(dome::cli::nonNegative())
      ->capture_default_str();
  app.add_option("--light-cone", o.lights.coneDegrees,
                 "Only lights within this angle of the camera, seen from the rig's centre (degrees)")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  app.add_option("--dark", s.dark, "Dark frames c<id:03>.exr (or dark.exr for all), subtracted from every image; "
                                   "default: CAPTURE/darks when it exists");
  app.add_flag("--no-dark", s.noDark, "Subtract no dark frame, even when CAPTURE/darks exists");
  app.add_option("--holder", s.holder,
                 "Holder plate at z = --holder-height: auto (left out of the masks when the capture shows one), "
                 "plane (always looked for), off")
      ->check(CLI::IsMember({"auto", "plane", "off"}))
      ->capture_default_str();
  app.add_option("--holder-height", o.holder.height, "Height of the holder plate (world metres)")->capture_default_str();
  app.add_option("--holder-tolerance", o.holder.tolerance,
                 "A pixel matches the plate under a light when |L - a S| <= this times a S plus 3 sigma")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--holder-share", o.holder.minShare,
                 "auto: the plate is there when, in the median camera, this share of the bright pixels on the plane "
                 "are the plate's and reach the dark or the frame")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--holder-margin", o.holder.margin,
                 "Pixels of plate kept beside the object (a rim under a flash may look like the plate); -1: 2 with "
                 "fewer than 3 lights per camera, 0 with more")
      ->check(CLI::Range(-1, 100))
      ->capture_default_str();
  app.add_option("--open", o.silhouette.openRadius, "Morphological opening radius (px)")->check(dome::cli::nonNegative());
  app.add_option("--close", o.silhouette.closeRadius, "Morphological closing radius (px)")->check(dome::cli::nonNegative());
  app.add_option("--min-component", o.silhouette.minComponentArea, "Remove inside components smaller than this (px)");
  app.add_option("--max-hole", o.silhouette.maxHoleArea, "Fill enclosed holes smaller than this (px)");
  app.add_option("--masks", s.maskFolder, "Read masks c<id:03>.png from this folder instead of thresholding");
  app.add_flag("--skip-degenerate", o.skipDegenerate, "Leave out cameras whose mask is empty, full or cut on all sides");
}

// The thresholds chosen, per camera and in summary, and the holder plate.
nlohmann::json thresholdReport(const Silhouettes& sil) {
  nlohmann::json cameras = nlohmann::json::array();
  for (const CameraThreshold& t : sil.thresholds) {
    nlohmann::json c = {{"camera", t.cameraId}, {"method", t.method}, {"threshold", t.threshold},
                        {"lights", t.lights}, {"darkFrame", t.darkFrame}};
    if (t.method == "noise") c["level"] = t.level, c["sigma"] = t.sigma, c["pooledNoise"] = t.pooledNoise;
    if (sil.holder.mode != HolderMode::Off) c["plateShare"] = t.plateShare;
    if (sil.holder.present) c["holderPixels"] = t.holderPixels;
    cameras.push_back(c);
  }
  nlohmann::json report = {{"cameras", cameras}};
  if (!sil.thresholds.empty()) {
    std::vector<const CameraThreshold*> order;
    for (const CameraThreshold& t : sil.thresholds) order.push_back(&t);
    std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->threshold < b->threshold; });
    report["min"] = {{"camera", order.front()->cameraId}, {"threshold", order.front()->threshold}};
    report["median"] = order[order.size() / 2]->threshold;
    report["max"] = {{"camera", order.back()->cameraId}, {"threshold", order.back()->threshold}};
  }
  report["holder"] = {{"mode", holderModeName(sil.holder.mode)}, {"present", sil.holder.present},
                      {"ratio", sil.holder.ratio}, {"bandRatio", sil.holder.bandRatio},
                      {"share", sil.holder.share}, {"samples", sil.holder.samples}};
  return report;
}

void printThresholdLine(const Silhouettes& sil, double holderHeight) {
  if (sil.thresholds.empty()) return;
  nlohmann::json r = thresholdReport(sil);
  int minLights = 1 << 30, maxLights = 0;
  std::string pooled;
  for (const CameraThreshold& t : sil.thresholds) {
    minLights = std::min(minLights, t.lights), maxLights = std::max(maxLights, t.lights);
    if (t.pooledNoise) pooled += (pooled.empty() ? "" : ", ") + std::to_string(t.cameraId);
  }
  std::string lights = minLights == maxLights ? std::to_string(minLights) : std::to_string(minLights) + " to " +
                                                                               std::to_string(maxLights);
  std::fprintf(stderr, "dome-recon: thresholds (%s, %s light%s per camera): min %.3g (camera %d), median %.3g, max %.3g (camera %d)\n",
               sil.thresholds.front().method.c_str(), lights.c_str(), maxLights == 1 ? "" : "s",
               r["min"]["threshold"].get<double>(), r["min"]["camera"].get<int>(), r["median"].get<double>(),
               r["max"]["threshold"].get<double>(), r["max"]["camera"].get<int>());
  if (!pooled.empty())
    std::fprintf(stderr, "dome-recon: cameras %s see no backdrop of their own; they use the capture's backdrop noise\n",
                 pooled.c_str());
  if (sil.holder.present)
    std::fprintf(stderr, "dome-recon: holder plate at z = %g left out: albedo/pi %.3g; in the median camera it is "
                         "%.0f%% of the bright pixels on the plane\n",
                 holderHeight, sil.holder.ratio, 100 * sil.holder.share);
}

void addCarveOptions(CLI::App& app, Settings& s) {
  app.add_option("--resolution", s.resolution, "Voxels along the grid box's longest side")->check(CLI::Range(1, 1024));
  app.add_option("--box", s.box, "Grid box x0 y0 z0 x1 y1 z1 (metres); default: the silhouette cones' bounds, z >= 0")
      ->expected(6);
  app.add_option("--carver", s.carver, "Carver: cpu (hierarchical, OpenMP) or gl (OpenGL through EGL)")
      ->check(CLI::IsMember({"cpu", "gl"}));
  app.add_option("--gl-precision", s.glPrecision, "GL carver arithmetic: double (matches cpu) or float")
      ->check(CLI::IsMember({"double", "float"}));
  app.add_option("--gl-platform", s.glPlatform,
                 "GL carver's EGL platform: auto (a hardware EGL device, else surfaceless), device (the EGL device "
                 "platform only, Mesa's software device when no hardware one), surfaceless")
      ->check(CLI::IsMember({"auto", "device", "surfaceless"}));
  app.add_flag("--conservative", s.carve.conservative, "Carve a voxel only when its whole footprint is outside");
  app.add_option("--tolerance", s.carve.tolerance, "Keep voxels that at most this many views reject")
      ->check(dome::cli::nonNegative());
}

void addMeshOptions(CLI::App& app, Settings& s) {
  app.add_option("--refine-steps", s.mc.refineSteps, "Bisection steps per vertex against the silhouettes (0: midpoints)")
      ->check(CLI::Range(0, 30));
  app.add_option("--smooth", s.smooth, "Taubin smoothing iterations")->check(dome::cli::nonNegative());
  app.add_option("--faces", s.faces, "Decimate to at most this many triangles (0: keep all)");
}

Silhouettes loadSilhouettes(Settings& s, Capture& capture) {
  capture = readCapture(s.capture);
  if (s.threshold >= 0) s.source.silhouette.threshold = s.threshold;
  s.source.silhouette.method = parseThresholdMethod(s.thresholdMethod);
  s.source.holder.mode = parseHolderMode(s.holder);
  if (s.noDark && !s.dark.empty()) throw InputError("--dark and --no-dark: give one of them");
  if (s.noDark) s.source.darkFolder = std::filesystem::path();
  if (!s.dark.empty()) s.source.darkFolder = std::filesystem::path(s.dark);
  if (!s.maskFolder.empty()) s.source.maskFolder = std::filesystem::path(s.maskFolder);
  ProgressBar bar("silhouettes", capture.rig.cameras.size(), s.common.quiet);
  Silhouettes sil = silhouettesFromCapture(capture, s.source, &bar);
  bar.finish();
  if (!s.common.quiet) printThresholdLine(sil, s.source.holder.height);
  for (const std::string& skipped : sil.skipped) std::fprintf(stderr, "dome-recon: skipped %s\n", skipped.c_str());
  if (!s.masksOut.empty()) std::filesystem::create_directories(s.masksOut);
  if (!s.masksOut.empty())
    for (size_t v = 0; v < sil.cameras.size(); ++v) writeMaskPng(maskPath(s.masksOut, sil.cameras[v].id), sil.masks[v]);
  return sil;
}

// `viewSets`: also the CPU carver's side output, for the mesher (hull).
Occupancy carveHull(const Settings& s, const SilhouetteViews& views, nlohmann::json& report,
                    CarveViewSets* viewSets = nullptr) {
  Eigen::AlignedBox3d box;
  if (!s.box.empty()) {
    box = Eigen::AlignedBox3d(Eigen::Vector3d(s.box[0], s.box[1], s.box[2]), Eigen::Vector3d(s.box[3], s.box[4], s.box[5]));
    if (!(box.max().array() > box.min().array()).all()) throw InputError("--box: each maximum must exceed its minimum");
  } else {
    box = hullBounds(views, s.carve);
  }
  VoxelGrid grid = gridForBox(box, s.resolution);
  auto start = std::chrono::steady_clock::now();
  Occupancy occ;
  if (s.carver == "gl") {
    GlCarver gl(parseGlPlatform(s.glPlatform));
    ProgressBar bar("carve (gl)", size_t(grid.dims.z()), s.common.quiet);
    occ = gl.carve(views, grid, s.carve, {s.glPrecision == "float" ? GlPrecision::Float : GlPrecision::Double}, &bar);
    bar.finish();
    report["glDevice"] = gl.description();
  } else {
    ProgressBar bar("carve", hierarchicalCarveSteps(), s.common.quiet);
    occ = carveHierarchical(views, grid, s.carve, &bar, nullptr, viewSets);
    bar.finish();
  }
  report["carveSeconds"] = secondsSince(start);
  report["grid"] = {{"dims", {grid.dims.x(), grid.dims.y(), grid.dims.z()}},
                    {"origin", {grid.origin.x(), grid.origin.y(), grid.origin.z()}},
                    {"voxelSize", grid.voxelSize}};
  report["insideVoxels"] = occ.insideCount();
  if (occ.insideCount() == 0) throw InputError(s.capture + ": the visual hull is empty (check the silhouettes and the box)");
  return occ;
}

void meshHull(const Settings& s, const Occupancy& occ, const SilhouetteViews* views, nlohmann::json& report,
              const CarveViewSets* viewSets = nullptr) {
  auto start = std::chrono::steady_clock::now();
  ProgressBar bar("mesh", size_t(occ.grid.dims.z() + 1), s.common.quiet);
  MarchingCubesStats stats;
  TriangleMesh mesh = marchingCubes(occ, views, s.carve, s.mc, &stats, &bar, viewSets);
  bar.finish();
  if (s.smooth > 0) taubinSmooth(mesh, s.smooth);
  if (s.faces > 0 && mesh.triangleCount() > s.faces) mesh = decimate(mesh, s.faces);
  MeshReport check = checkMesh(mesh);
  // By construction this holds; a failure here is a bug, not bad input.
  if (!check.watertight()) throw std::runtime_error("mesh is not watertight: " + check.summary());
  writePly(s.out, mesh);
  report["meshSeconds"] = secondsSince(start);
  report["mesh"] = {{"file", s.out},     {"vertices", mesh.vertexCount()}, {"triangles", mesh.triangleCount()},
                    {"genus", check.genus}, {"components", check.components}, {"volume", check.signedVolume},
                    {"refinedVertices", stats.refinedVertices}};
}

void printReport(const Settings& s, const nlohmann::json& report) {
  if (s.common.json) {
    std::cout << report.dump(2) << "\n";
    return;
  }
  for (auto it = report.begin(); it != report.end(); ++it) {
    if (it.key() == "thresholds") {  // the per-camera list is for --json; here the summary
      nlohmann::json summary = it.value();
      summary.erase("cameras");
      std::cout << it.key() << ": " << summary.dump() << "\n";
      continue;
    }
    std::cout << it.key() << ": " << it.value().dump() << "\n";
  }
}

}  // namespace
}  // namespace dome::recon

int runReconTool(int argc, char** argv) {
  using namespace dome;
  using namespace dome::recon;
  CLI::App app{"dome-recon: visual hull of a dome capture, as a closed triangle mesh", "dome-recon"};
  cli::configureApp(app);
  app.require_subcommand(1);
  Settings s;

  auto withCommon = [&](CLI::App* sub) {
    cli::addQuietOption(*sub, s.common);
    cli::addJsonOption(*sub, s.common);
    cli::addThreadsOption(*sub, s.common);
  };

  CLI::App* sil = app.add_subcommand("silhouettes", "Threshold each camera's flash image and write the masks as PNG");
  addSilhouetteOptions(*sil, s);
  sil->add_option("--out", s.masksOut, "Folder for the masks (c<id:03>.png)")->required();
  withCommon(sil);
  sil->callback([&] {
    cli::applyThreads(s.common);
    Capture capture;
    Silhouettes result = loadSilhouettes(s, capture);
    nlohmann::json report = {{"cameras", result.cameras.size()}, {"skipped", result.skipped}, {"masks", s.masksOut}};
    if (!result.thresholds.empty()) report["thresholds"] = thresholdReport(result);
    printReport(s, report);
  });

  CLI::App* carve = app.add_subcommand("carve", "Carve the visual hull into an occupancy grid file");
  addSilhouetteOptions(*carve, s);
  addCarveOptions(*carve, s);
  carve->add_option("--out", s.out, "Occupancy file to write")->required();
  carve->add_option("--masks-out", s.masksOut, "Also write the masks here (debugging)");
  withCommon(carve);
  carve->callback([&] {
    cli::applyThreads(s.common);
    Capture capture;
    Silhouettes result = loadSilhouettes(s, capture);
    SilhouetteViews views(result.cameras, result.masks);
    nlohmann::json report = {{"cameras", result.cameras.size()}, {"skipped", result.skipped}};
    if (!result.thresholds.empty()) report["thresholds"] = thresholdReport(result);
    Occupancy occ = carveHull(s, views, report);
    writeOccupancy(s.out, occ);
    report["occupancy"] = s.out;
    printReport(s, report);
  });

  CLI::App* mesh = app.add_subcommand("mesh", "Marching cubes over an occupancy file, refined against the silhouettes");
  addSilhouetteOptions(*mesh, s);
  addMeshOptions(*mesh, s);
  mesh->add_option("--occupancy", s.occupancyIn, "Occupancy file from `carve`")->required();
  mesh->add_flag("--conservative", s.carve.conservative, "The occupancy was carved conservatively");
  mesh->add_option("--tolerance", s.carve.tolerance, "The tolerance the occupancy was carved with");
  mesh->add_option("--out", s.out, "Mesh to write (binary PLY with normals)")->required();
  withCommon(mesh);
  mesh->callback([&] {
    cli::applyThreads(s.common);
    Occupancy occ = readOccupancy(s.occupancyIn);
    Capture capture;
    Silhouettes result = loadSilhouettes(s, capture);
    SilhouetteViews views(result.cameras, result.masks);
    nlohmann::json report = {{"cameras", result.cameras.size()}, {"insideVoxels", occ.insideCount()}};
    if (!result.thresholds.empty()) report["thresholds"] = thresholdReport(result);
    meshHull(s, occ, &views, report);
    printReport(s, report);
  });

  CLI::App* hull = app.add_subcommand("hull", "Silhouettes, carving and meshing in one run");
  addSilhouetteOptions(*hull, s);
  addCarveOptions(*hull, s);
  addMeshOptions(*hull, s);
  hull->add_option("--out", s.out, "Mesh to write (binary PLY with normals)")->required();
  hull->add_option("--masks-out", s.masksOut, "Also write the masks here (debugging)");
  hull->add_option("--occupancy-out", s.occupancyOut, "Also write the occupancy grid");
  withCommon(hull);
  hull->callback([&] {
    cli::applyThreads(s.common);
    Capture capture;
    Silhouettes result = loadSilhouettes(s, capture);
    SilhouetteViews views(result.cameras, result.masks);
    nlohmann::json report = {{"cameras", result.cameras.size()}, {"skipped", result.skipped}};
    if (!result.thresholds.empty()) report["thresholds"] = thresholdReport(result);
    // The carver's view sets spare the mesher classifying them again (the
    // same mesh; `mesh` on an occupancy file classifies them itself).
    CarveViewSets viewSets;
    Occupancy occ = carveHull(s, views, report, &viewSets);
    if (!s.occupancyOut.empty()) writeOccupancy(s.occupancyOut, occ);
    meshHull(s, occ, &views, report, &viewSets);
    printReport(s, report);
  });

  return cli::runApp(app, argc, argv);
}
