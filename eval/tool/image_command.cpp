// dome-eval image: appearance error of an image against a reference image.
#include "dome/cli/tool.h"
#include "dome/datasets/error.h"
#include "dome/datasets/image.h"
#include "dome/eval/color_map.h"
#include "dome/eval/geometric_error.h"
#include "dome/eval/image_error.h"
#include "eval_commands.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

namespace dome::eval {
namespace {

struct ImageArgs {
  cli::CommonOptions common;
  std::string test, reference, mask, errorMap;
  std::string mapMetric = "de2000";
  double mapMax = 0;
  ImageErrorOptions options;
};

const std::map<std::string, ErrorMapKind>& mapKinds() {
  static const std::map<std::string, ErrorMapKind> kinds = {{"abs", ErrorMapKind::Absolute},
                                                            {"relmse", ErrorMapKind::Relative},
                                                            {"de2000", ErrorMapKind::DeltaE2000},
                                                            {"ssim", ErrorMapKind::Ssim}};
  return kinds;
}


void printValue(const char* name, double value) {
  if (std::isfinite(value)) std::printf("%-16s %.6g\n", name, value);
  else std::printf("%-16s inf\n", name);
}

void runImage(const ImageArgs& args) {
  cli::applyThreads(args.common);
  Image test = readImage(args.test);
  Image reference = readImage(args.reference);
  if (test.width != reference.width || test.height != reference.height)
    throw InputError(args.test + " is " + std::to_string(test.width) + "x" + std::to_string(test.height) + ", " +
                     args.reference + " is " + std::to_string(reference.width) + "x" +
                     std::to_string(reference.height));
  ImageMask mask;
  if (!args.mask.empty()) mask = readMask(args.mask, reference.width, reference.height);

  ImageError error = computeImageError(test, reference, mask, args.options);
  nlohmann::json json = jsonFromImageError(error);
  json["test"] = args.test;
  json["reference"] = args.reference;
  if (!args.mask.empty()) json["mask"] = args.mask;

  double mapMax = args.mapMax;
  if (!args.errorMap.empty()) {
    std::vector<float> values = perPixelError(test, reference, mapKinds().at(args.mapMetric), args.options);
    if (!(mapMax > 0)) {
      // Default range: up to the 99th percentile inside the mask, so a few outliers do not flatten the map.
      std::vector<double> inside;
      for (size_t i = 0; i < values.size(); ++i)
        if ((mask.empty() || mask[i]) && !std::isnan(values[i])) inside.push_back(values[i]);
      mapMax = inside.empty() ? 1.0 : distanceStats(inside).p99;
      if (!(mapMax > 0)) mapMax = 1.0;
    }
    writePngSrgb(args.errorMap, falseColorImage(values, test.width, test.height, 0.0, mapMax, mask));
    json["error_map"] = {{"path", args.errorMap}, {"metric", args.mapMetric}, {"color_map", "viridis"},
                         {"range", {0.0, mapMax}}};
  }

  if (args.common.json) {
    std::printf("%s\n", json.dump(2).c_str());
    return;
  }
  std::printf("%-16s %zu\n", "pixels", error.pixels);
  printValue("rmse", error.rmse);
  printValue("rel_mse", error.relMse);
  printValue("psnr_linear", error.psnrLinear);
  printValue("psnr_srgb", error.psnrSrgb);
  printValue("ssim", error.ssim);
  printValue("de2000_mean", error.deltaE2000Mean);
  printValue("de2000_p95", error.deltaE2000P95);
  printValue("de2000_max", error.deltaE2000Max);
  if (!args.errorMap.empty())
    std::printf("%-16s %s (%s over [0, %.6g], viridis)\n", "error_map", args.errorMap.c_str(),
                args.mapMetric.c_str(), mapMax);
}

}  // namespace

void addImageCommand(CLI::App& app) {
  auto args = std::make_shared<ImageArgs>();
  CLI::App* sub = app.add_subcommand("image", "Appearance error of an image against a reference image");
  sub->add_option("test", args->test, "Image to evaluate (EXR linear; 8/16-bit files are linearised)")
      ->required()->check(CLI::ExistingFile);
  sub->add_option("reference", args->reference, "Reference image of the same size")->required()->check(CLI::ExistingFile);
  sub->add_option("--mask", args->mask, "Mask image of the same size: non-zero pixels are compared")->check(CLI::ExistingFile);
  sub->add_option("--peak", args->options.peak, "Peak of the linear PSNR")->check(dome::cli::positive());
  sub->add_option("--exposure", args->options.exposureStops,
                  "Exposure in stops of the tone mapping (clamp(v * 2^exposure, 0, 1), sRGB curve) for PSNR-sRGB, SSIM, CIEDE2000");
  sub->add_option("--rel-eps", args->options.relMseEpsilon, "eps of relMSE = mean((a - b)^2 / (b^2 + eps))")
      ->check(dome::cli::positive());
  sub->add_option("--error-map", args->errorMap, "Write a false-colour (viridis) PNG of the per-pixel error");
  sub->add_option("--map-metric", args->mapMetric, "Error in the map: abs (mean |a - b|), relmse, de2000 or ssim (1 - SSIM)")
      ->check(CLI::IsMember({"abs", "relmse", "de2000", "ssim"}));
  sub->add_option("--map-max", args->mapMax, "Error at the top (yellow) of the map (0: its 99th percentile in the mask)")
      ->check(dome::cli::nonNegative());
  cli::addJsonOption(*sub, args->common);
  cli::addThreadsOption(*sub, args->common);
  sub->callback([args] { runImage(*args); });
}

}  // namespace dome::eval
