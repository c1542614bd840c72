// dome-eval synth: render a synthetic dome capture of a known object with its ground truth.
#include "dome/cli/tool.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/eval/synthetic_capture.h"
#include "eval_commands.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

namespace dome::eval {
namespace {

struct SynthArgs {
  cli::CommonOptions common;
  std::string output, material = "leather", materialJson, pairs = "all", pairList, quantise = "none";
  std::vector<double> flashIntensity{2, 2, 2};
  bool flat = false, floatExr = false;
  SynthSpec spec;
};

// A pair list: JSON [[camera, light], ...] or text lines "camera light".
std::vector<std::pair<int, int>> readPairList(const std::string& path) {
  std::string text = readFile(path);
  std::vector<std::pair<int, int>> pairs;
  auto json = nlohmann::json::parse(text, nullptr, false);
  if (!json.is_discarded()) {
    if (!json.is_array()) throw InputError(path + ": expected a JSON array of [camera, light] pairs");
    for (const auto& p : json) {
      if (!p.is_array() || p.size() != 2 || !p[0].is_number_integer() || !p[1].is_number_integer())
        throw InputError(path + ": each pair must be [camera, light], got " + p.dump());
      pairs.push_back({p[0].get<int>(), p[1].get<int>()});
    }
    return pairs;
  }
  std::istringstream lines(text);
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::istringstream fields(line);
    int c, l;
    if (!(fields >> c >> l)) throw InputError(path + ":" + std::to_string(number) + ": expected 'camera light'");
    pairs.push_back({c, l});
  }
  return pairs;
}

void runSynth(SynthArgs& args) {
  cli::applyThreads(args.common);
  SynthSpec& spec = args.spec;
  spec.seed = args.common.seed;
  spec.material = makeMesoMaterial(args.material);
  if (!args.materialJson.empty()) {
    // The file's parameters, each missing one at its default (the same
    // defaults --material starts from); its kind is --material's unless the
    // file names one.
    nlohmann::json parameters = readJsonFile(args.materialJson);
    if (!parameters.contains("kind")) parameters["kind"] = args.material;
    spec.material = mesoMaterialFromJson(parameters, args.materialJson);
  }
  spec.displaced = !args.flat;
  spec.flashIntensity = Eigen::Vector3d(args.flashIntensity[0], args.flashIntensity[1], args.flashIntensity[2]);
  spec.halfFloat = !args.floatExr;
  spec.sensor.quantisation = quantisationFromName(args.quantise);
  if (args.pairs == "diagonal") spec.pairs = SynthSpec::Pairs::Diagonal;
  else if (args.pairs == "all") spec.pairs = SynthSpec::Pairs::All;
  else if (args.pairs == "list") spec.pairs = SynthSpec::Pairs::List;
  else throw InputError("--pairs: expected diagonal, all or list, got '" + args.pairs + "'");
  if (spec.pairs == SynthSpec::Pairs::List) {
    if (args.pairList.empty()) throw InputError("--pairs list needs --pair-list FILE");
    spec.pairList = readPairList(args.pairList);
  }

  // How many images: for the progress bar.
  size_t cameras = synthDirections(spec).size();
  size_t images = spec.pairs == SynthSpec::Pairs::Diagonal ? cameras
                  : spec.pairs == SynthSpec::Pairs::All    ? cameras * cameras
                                                           : spec.pairList.size();
  ProgressBar progress("synth", images, args.common.quiet);
  SynthResult result = writeSyntheticCapture(spec, args.output, &progress);
  progress.finish();
  nlohmann::json summary{{"folder", args.output},
                         {"images", result.images},
                         {"seconds", result.seconds},
                         {"rays", result.rays},
                         {"rays_per_second", result.seconds > 0 ? result.rays / result.seconds : 0.0}};
  if (args.common.json) {
    std::printf("%s\n", summary.dump(2).c_str());
  } else {
    std::printf("capture   %s\nimages    %zu\nseconds   %.2f\nrays/s    %.3g\n", args.output.c_str(), result.images,
                result.seconds, result.seconds > 0 ? result.rays / result.seconds : 0.0);
  }
}

}  // namespace

void addSynthCommand(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  SynthSpec& s = args->spec;
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Render a synthetic dome capture of a known object (capture folder + groundtruth/). Each image: one flash "
      "(point light, inverse-square falloff), shadows, optional one-bounce interreflection, a sensor model.");
  cmd->add_option("-o,--output", args->output, "Capture folder to write")->required();
  cmd->add_option("--object", s.object.shape, "sphere, torus, sample, echinite, or a mesh file (PLY/OBJ/OFF)");
  cmd->add_option("--size", s.object.size, "Largest extent of sphere, torus, sample or mesh file (m)");
  cmd->add_option("--float-height", s.object.floatHeight, "Lowest point above the holder plane z = 0 (m)");
  cmd->add_option("--material", args->material, "Mesostructure material: leather, fabric, wood or plain");
  cmd->add_option("--material-json", args->materialJson, "JSON file of material parameters (see datasets/README.md)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--flat", args->flat, "Render the flat SVBRDF without its displacement");
  cmd->add_option("--rings", s.rings, "First N rings of the 151-direction Bonn layout")->check(CLI::Range(1, 10));
  cmd->add_option("--every", s.every, "Of those directions, every K-th: a sparse dome over the same rings")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--radius", s.radius, "Dome radius (m)")->check(dome::cli::positive());
  cmd->add_option("--width", s.width, "Image width (px)")->check(dome::cli::positive());
  cmd->add_option("--height", s.height, "Image height (px)")->check(dome::cli::positive());
  cmd->add_option("--focal", s.focalPx, "Focal length (px); 0 frames the object in 80% of the shorter side");
  cmd->add_option("--flash-offset", s.flashOffset, "Distance of each flash above its lens (m)");
  cmd->add_option("--flash-intensity", args->flashIntensity, "Flash radiant intensity, RGB (W/sr)")->expected(3);
  cmd->add_option("--pairs", args->pairs, "Which (camera, light) pairs: diagonal, all, or list");
  cmd->add_option("--pair-list", args->pairList, "File of pairs for --pairs list: JSON [[c, l], ...] or lines 'c l'")
      ->check(CLI::ExistingFile);
  cmd->add_option("--spp", s.samplesPerPixel, "Samples per pixel (stratified when a square)")->check(dome::cli::positive());
  cmd->add_flag("--interreflection", s.interreflection, "Add one bounce of interreflection");
  cmd->add_option("--exposure", s.sensor.exposure, "Sensor exposure: radiance times this; 1 saturates")
      ->check(dome::cli::positive());
  cmd->add_flag("--noise", s.sensor.noise, "Poisson-Gaussian sensor noise");
  cmd->add_option("--full-well", s.sensor.fullWellElectrons, "Electrons at saturation (shot noise)");
  cmd->add_option("--read-noise", s.sensor.readNoise, "Read noise standard deviation (fraction of saturation)");
  cmd->add_option("--quantise", args->quantise, "none (EXR), srgb8 (8-bit sRGB PNG) or linear16 (16-bit TIFF)");
  cmd->add_flag("--float", args->floatExr, "Write 32-bit float EXR instead of half");
  cmd->add_option("--name", s.name, "Capture name in rig.json");
  cli::addSeedOption(*cmd, args->common);
  cli::addThreadsOption(*cmd, args->common);
  cli::addQuietOption(*cmd, args->common);
  cli::addJsonOption(*cmd, args->common);
  cmd->callback([args] { runSynth(*args); });
}

}  // namespace dome::eval
