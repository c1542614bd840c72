// dome-eval btf: per-stage appearance error of the BTF stages against the
// ground-truth BTF (the ground-truth material resampled onto the hull's texels).
#include "dome/btf/btf_file.h"
#include "dome/cli/tool.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/mesh.h"
#include "dome/eval/btf_error.h"
#include "eval_commands.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {
namespace {

struct BtfArgs {
  cli::CommonOptions common;
  std::string capture, uvMesh, measured, completed, compressed, truthOut, report, completeOut;
  int gutter = 2;
  bool includeGutter = false, noVisibility = false;
};

MesoMaterial readMaterial(const fs::path& path) {
  if (!fs::exists(path)) throw InputError(path.string() + ": missing (not a synthetic capture with ground truth?)");
  nlohmann::json j = readJsonFile(path);
  return mesoMaterialFromJson(j, path.string());
}

void printError(const char* name, const nlohmann::json& j) {
  if (j.is_null()) return;
  auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : std::nan(""); };
  std::printf("%-30s rmse %.5g  relative %.4g  psnr %.2f dB  (%zu entries)\n", name, num(j["rmse"]),
              num(j["relative_error"]), num(j["psnr"]), j["entries"].get<size_t>());
}

void runBtf(const BtfArgs& a) {
  cli::applyThreads(a.common);
  fs::path truthDir = fs::path(a.capture) / "groundtruth";
  fs::path surfacePath = truthDir / "surface.ply";
  if (!fs::exists(surfacePath)) throw InputError(surfacePath.string() + ": missing (not a synthetic capture with ground truth?)");
  TriangleMesh surface = readMesh(surfacePath);
  MesoMaterial material = readMaterial(truthDir / "material.json");
  TriangleMesh uvMesh = readMesh(a.uvMesh);
  if (uvMesh.uvs.size() != uvMesh.positions.size()) throw InputError(a.uvMesh + ": no texture coordinates per vertex");
  if (uvMesh.normals.size() != uvMesh.positions.size()) uvMesh.normals = computeVertexNormals(uvMesh);

  btf::BtfReader measured(a.measured);  // for the atlas size; names the file on error
  btf::TexelSurface texels = texelSurfaceFromUvMesh(uvMesh, measured.width(), measured.height(), a.gutter);
  GroundTruthBtfOptions options;
  options.visibility = !a.noVisibility;
  GroundTruthBtf truth(surface, material, options);

  BtfStageInputs in;
  in.measured = a.measured;
  in.completed = a.completed;
  in.compressed = a.compressed;
  in.truthOut = a.truthOut;
  in.includeGutter = a.includeGutter;
  ProgressBar progress("btf error", texels.size(), a.common.quiet);
  nlohmann::json figures = evaluateBtfStages(truth, texels, in, &progress);
  progress.finish();
  figures["capture"] = a.capture;
  figures["uv_mesh"] = a.uvMesh;
  figures["measured"] = a.measured;
  if (!a.completed.empty()) figures["completed"] = a.completed;
  if (!a.compressed.empty()) figures["compressed"] = a.compressed;
  figures["visibility"] = options.visibility;
  if (!a.completeOut.empty()) {
    btf::Btf complete = completeTexels(a.measured, texels);
    if (complete.width > 0) btf::writeBtf(a.completeOut, complete);
    figures["complete_texels"] = {{"count", complete.width}, {"file", complete.width > 0 ? json(a.completeOut) : json(nullptr)}};
  }
  if (!a.report.empty()) writeFileAtomically(a.report, figures.dump(2) + "\n");

  if (a.common.json) {
    std::printf("%s\n", figures.dump(2).c_str());
    return;
  }
  std::printf("texels evaluated               %zu of %zu (hull to truth: mean %.4g, max %.4g)\n",
              figures["truth"]["evaluated_texels"].get<size_t>(), figures["truth"]["texels"].get<size_t>(),
              figures["truth"]["surface_distance_mean"].get<double>(), figures["truth"]["surface_distance_max"].get<double>());
  printError("measured vs truth (present)", figures["measured_vs_truth"]);
  if (figures.contains("completed_vs_truth_missing")) {
    printError("completed vs truth (missing)", figures["completed_vs_truth_missing"]);
    printError("  of them in seen texels", figures["completed_vs_truth_missing_seen"]);
    for (const auto& [reason, e] : figures["completed_vs_truth_missing_seen_by_reason"].items())
      printError(("    " + reason).c_str(), e);
    printError("  in unseen texels", figures["completed_vs_truth_unseen"]);
    printError("completed vs truth (present)", figures["completed_vs_truth_present"]);
    printError("completed vs truth (all)", figures["completed_vs_truth"]);
  }
  if (figures.contains("compressed_vs_measured")) {
    printError("compressed vs measured (pres.)", figures["compressed_vs_measured"]);
    printError("compressed vs truth (all)", figures["compressed_vs_truth"]);
  }
}

}  // namespace

void addBtfCommand(CLI::App& app) {
  auto a = std::make_shared<BtfArgs>();
  CLI::App* cmd = app.add_subcommand(
      "btf", "Per-stage BTF error against the ground-truth BTF (the capture's ground-truth material resampled onto "
             "the hull's texels): measured vs truth on present entries, completed vs truth on the entries the "
             "measurement marked missing, compressed vs measured");
  cmd->add_option("--capture", a->capture, "Synthetic capture folder (with groundtruth/)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--uv-mesh", a->uvMesh, "The hull with its atlas uvs, as dome-btf fit --uv-mesh writes it")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("--measured", a->measured, "Measured BTF (raw, with its missing mask)")->required()->check(CLI::ExistingPath);
  cmd->add_option("--completed", a->completed, "Completed BTF (raw)")->check(CLI::ExistingPath);
  cmd->add_option("--compressed", a->compressed, "Compressed BTF: decoded (raw) or compressed (any codec)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--truth-out", a->truthOut, "Also write the ground-truth BTF (raw, same atlas and directions)");
  cmd->add_option("--complete-texels-out", a->completeOut,
                  "Also write the measured BTF's complete texels (nothing missing) as one row, for dome-btf bench "
                  "--what completion --input");
  cmd->add_option("--report", a->report, "Also write the figures as JSON to this file");
  cmd->add_option("--gutter", a->gutter, "Gutter texels of the atlas (as given to dome-btf fit)")->check(dome::cli::nonNegative());
  cmd->add_flag("--include-gutter", a->includeGutter, "Count gutter texels too (they repeat their chart's texels)");
  cmd->add_flag("--no-visibility", a->noVisibility,
                "Evaluate the material without the ground truth's own shadowing and masking");
  cli::addThreadsOption(*cmd, a->common);
  cli::addQuietOption(*cmd, a->common);
  cli::addJsonOption(*cmd, a->common);
  cmd->callback([a] { runBtf(*a); });
}

}  // namespace dome::eval
