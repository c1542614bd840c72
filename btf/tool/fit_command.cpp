// dome-btf fit: measure the BTF of a captured object over a texture atlas of
// its hull (parameterisation, then resampling with visibility).
#include "dome/btf/btf_file.h"
#include "dome/btf/measurement.h"
#include "dome/btf/parameterisation.h"
#include "dome/btf/rig_layout.h"
#include "dome/btf/texel_footprint.h"
#include "dome/cli/tool.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/error.h"
#include "dome/datasets/mesh.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace dome::btf {
namespace {

struct FitArgs {
  cli::CommonOptions common;
  std::string capture, hull, output, uvMesh, report;
  double texelSizeMm = 0;  // 0: from --atlas, else from the rig
  int atlasResolution = 0;
  int gutter = 1;
  double texelScale = 0.5;  // rig texel size: this times the mean pixel footprint
  double maxBtfGb = 4;      // rig texel size: no finer than keeps the raw BTF within this
  std::string directions = "rig";
  int layoutRings = 10;
  float maxGapDeg = 0;  // 0: from the rig (rig directions) or 12 (Bonn)
  MeasurementOptions measurement = [] {
    MeasurementOptions m;
    // Half a pixel: about the blur of a pixel's own area, which every
    // capture has (on a Cycles capture +1.2 dB of render PSNR, on a Dome one
    // +0.4 dB; a sigma of 1 pixel over-sharpens both).
    m.sharpenSigmaPx = 0.5f;
    return m;
  }();
};

// The common directions and their gap, as --directions says; JSON for the figures.
nlohmann::json chooseDirections(const FitArgs& a, const Capture& capture, const TriangleMesh& hull,
                                MeasurementOptions& m) {
  nlohmann::json j{{"source", a.directions}};
  if (a.directions == "bonn") {
    m.lights = m.views = bonnLayout(a.layoutRings);
    m.maxGapDeg = a.maxGapDeg > 0 ? a.maxGapDeg : 12.f;
  } else {
    RigLayout layout = rigLayout(capture.rig, boundingBox(hull).center().cast<double>());
    m.views = layout.views, m.lights = layout.lights;
    m.maxGapDeg = a.maxGapDeg > 0 ? a.maxGapDeg : layout.maxGapDeg;
    j["rig_views"] = layout.rigViews, j["rig_lights"] = layout.rigLights;
    j["spacing_deg"] = layout.spacingDeg;
  }
  j["views"] = m.views.size(), j["lights"] = m.lights.size(), j["max_gap_deg"] = m.maxGapDeg;
  return j;
}

void runFit(FitArgs& a) {
  cli::applyThreads(a.common);
  auto start = std::chrono::steady_clock::now();
  Capture capture = readCapture(a.capture, {false});
  TriangleMesh hull = readMesh(a.hull);
  if (hull.normals.size() != hull.positions.size()) hull.normals = computeVertexNormals(hull);

  // Texel size: --texel-size, else the one that fills --atlas, else the
  // captures' mean pixel footprint on the hull (texel_footprint.h).
  ParameterisationOptions param;
  std::string texelFrom = "texel-size";
  std::optional<RigFootprint> footprint;
  if (a.texelSizeMm > 0) {
    param.packing.texelSize = a.texelSizeMm * 1e-3;
  } else if (a.atlasResolution > 0) {
    param.packing.atlasResolution = a.atlasResolution;
    texelFrom = "atlas";
  }
  // The directions first: the rig's texel size depends on how many there are.
  nlohmann::json directions = chooseDirections(a, capture, hull, a.measurement);
  if (a.texelSizeMm <= 0 && a.atlasResolution <= 0) {
    // Half a pixel's footprint: each texel is resampled again when it is
    // rendered, so texels as large as the pixels blur what the images show
    // (measured on a Cycles capture: 1.2 dB of render PSNR). Coarser where
    // the raw BTF (half floats and a mask byte per entry, the atlas about
    // 3/4 charts) would pass --max-btf.
    footprint = rigFootprint(hull, capture.rig);
    const double entries = double(a.measurement.views.size() * a.measurement.lights.size());
    const double cap = std::sqrt(footprint->totalArea * entries * 7.0 / (0.75 * a.maxBtfGb * 1e9));
    param.packing.texelSize = std::max(a.texelScale * footprint->texelSize, cap);
    texelFrom = param.packing.texelSize > a.texelScale * footprint->texelSize ? "rig, --max-btf" : "rig";
  }
  param.packing.gutter = a.gutter;
  AtlasParameterisation atlas = parameterise(hull, param);
  if (!a.uvMesh.empty()) writeUvMesh(a.uvMesh, atlas);

  a.measurement.memoryBytes = a.common.memoryBytes();
  const MeasurementPlan plan = planMeasurement(capture.rig, coveredTexelCount(atlas.texels), a.measurement);
  ProgressBar progress("measure", plan.passes * capture.rig.cameras.size(), a.common.quiet);
  MeasurementReport report;
  measureBtfToFile(capture, hull, atlas.texels, a.measurement, a.output, &report, &progress);
  progress.finish();

  // Missing entries of covered texels by reason (btf.h), the reasons that occur.
  nlohmann::json byReason = nlohmann::json::object();
  for (int r = 1; r < kMissingReasonCount; ++r)
    if (report.missingByReason[size_t(r)]) byReason[missingReasonName(MissingReason(r))] = report.missingByReason[size_t(r)];
  nlohmann::json atlasFigures{{"width", atlas.report.width},
                              {"height", atlas.report.height},
                              {"texel_size_mm", atlas.report.texelSize * 1e3},
                              {"texel_size_from", texelFrom},
                              {"gutter", atlas.report.gutter},
                              {"used_fraction", atlas.report.usedFraction}};
  if (footprint)
    atlasFigures["rig_footprint"] = {{"footprint_mm", footprint->texelSize * 1e3},
                                     {"seen_area_fraction", footprint->seenArea / footprint->totalArea},
                                     {"cameras_per_face", footprint->meanCamerasPerFace}};
  nlohmann::json figures{
      {"btf", a.output},
      {"atlas", atlasFigures},
      {"parameterisation", reportToJson(atlas.report)},
      {"directions", directions},
      {"plan",
       {{"passes", plan.passes},
        {"texels_per_pass", plan.texelsPerPass},
        {"lights_per_group", plan.lightsPerGroup},
        {"peak_bytes_estimate", plan.peakBytes}}},
      {"measurement",
       {{"texels", report.texels},
        {"covered_texels", report.coveredTexels},
        {"complete_texels", report.completeTexels},
        {"entries", report.entries},
        {"missing_entries", report.missingEntries},
        {"missing_fraction", report.entries ? double(report.missingEntries) / double(report.entries) : 0.0},
        {"missing_by_reason", byReason},
        {"images_read", report.imagesRead},
        {"buffer_bytes", report.bufferBytes},
        {"seconds", report.seconds}}},
      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
  if (!a.uvMesh.empty()) figures["uv_mesh"] = a.uvMesh;
  if (!a.report.empty()) {
    FILE* f = std::fopen(a.report.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + a.report);
    std::fprintf(f, "%s\n", figures.dump(2).c_str());
    std::fclose(f);
  }
  if (a.common.json) {
    std::printf("%s\n", figures.dump(2).c_str());
  } else {
    std::printf("btf               %s\natlas             %d x %d texels, %d charts, %.1f%% used\n", a.output.c_str(),
                atlas.report.width, atlas.report.height, atlas.report.charts, 100.0 * atlas.report.usedFraction);
    std::printf("texel size        %.4g mm (from %s)\n", atlas.report.texelSize * 1e3,
                texelFrom == "rig"       ? "the rig's pixel footprint x --texel-scale"
                : texelFrom == "atlas"   ? "--atlas"
                : texelFrom == "texel-size" ? "--texel-size"
                                         : "the rig's pixel footprint, coarsened to keep within --max-btf");
    std::printf("covered texels    %zu (%zu complete)\nmissing entries   %.2f%%\n", report.coveredTexels,
                report.completeTexels,
                report.entries ? 100.0 * double(report.missingEntries) / double(report.entries) : 0.0);
    for (const auto& [reason, count] : byReason.items())
      std::printf("  %-15s %.2f%%\n", reason.c_str(), 100.0 * count.get<double>() / double(std::max<size_t>(1, report.entries)));
    std::printf("seconds           %.2f\n", figures["seconds"].get<double>());
  }
}

}  // namespace

void addFitCommand(CLI::App& app) {
  auto a = std::make_shared<FitArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fit", "Measure a BTF from a capture folder and its hull mesh: texture atlas of the hull, then every texel "
             "resampled onto common local directions with occluded or shadowed entries marked missing");
  cmd->add_option("capture", a->capture, "Capture folder (rig.json and images)")->required();
  cmd->add_option("hull", a->hull, "Hull mesh (PLY/OBJ/OFF), e.g. from dome-recon hull")->required();
  cmd->add_option("-o,--output", a->output, "BTF file to write (a .btf folder)")->required();
  cmd->add_option("--uv-mesh", a->uvMesh, "Also write the hull with its atlas uvs (PLY), for rendering");
  cmd->add_option("--texel-size", a->texelSizeMm,
                  "Texel size in millimetres (overrides --atlas). Default, with neither: --texel-scale times the "
                  "captures' mean pixel footprint on the hull (per face seen, the mean over the cameras that see "
                  "it of depth / focal length in pixels; area-weighted), coarser where the raw BTF would pass "
                  "--max-btf; the atlas then as large as the charts need")
      ->default_str("rig footprint");
  cmd->add_option("--texel-scale", a->texelScale, "Default texel size as a multiple of the rig's pixel footprint")
      ->check(dome::cli::positive());
  cmd->add_option("--max-btf", a->maxBtfGb,
                  "Default texel size: no finer than keeps the raw BTF within this many GB")
      ->check(dome::cli::positive());
  cmd->add_option("--atlas", a->atlasResolution,
                  "Square atlas of this resolution, at the finest texel size whose charts fit it")
      ->check(dome::cli::positive())
      ->default_str("none");
  cmd->add_option("--gutter", a->gutter,
                  "Texels around each chart that only it may use (1: what bilinear lookups read)")
      ->check(dome::cli::nonNegative());
  cmd->add_option("--directions", a->directions,
                  "Common directions: rig (the rig's own camera and light directions seen from the object, with "
                  "fill directions where the rig leaves the hemisphere uncovered) or bonn (the Bonn layout, --rings)")
      ->check(CLI::IsMember({"rig", "bonn"}));
  CLI::Option* rings = cmd->add_option("--rings", a->layoutRings,
                                       "The first N rings of the Bonn layout (implies --directions bonn)")
                           ->check(CLI::Range(1, 10));
  cmd->add_option("--max-gap", a->maxGapDeg,
                  "A common direction farther than this (degrees) from the measured ones is missing (0: 1.25 x the "
                  "rig's largest nearest-neighbour angle for rig directions, 12 for bonn)")
      ->check(dome::cli::nonNegative());
  cmd->add_option("--sharpen", a->measurement.sharpenSigmaPx,
                  "Deblur every image before sampling it by an unsharp mask of this Gaussian sigma (pixels; 0: none)")
      ->check(dome::cli::nonNegative());
  cmd->add_option("--sharpen-amount", a->measurement.sharpenAmount, "Strength of --sharpen")
      ->check(dome::cli::nonNegative());
  cmd->add_option("--report", a->report, "Also write the figures as JSON to this file");
  cli::addThreadsOption(*cmd, a->common);
  cli::addMemoryOption(*cmd, a->common);
  cli::addQuietOption(*cmd, a->common);
  cli::addJsonOption(*cmd, a->common);
  cmd->callback([a, cmd, rings] {
    if (rings->count() > 0) {
      if (cmd->get_option("--directions")->count() > 0 && a->directions != "bonn")
        throw InputError("--rings selects Bonn directions: it cannot go with --directions " + a->directions);
      a->directions = "bonn";
    }
    runFit(*a);
  });
}

}  // namespace dome::btf
