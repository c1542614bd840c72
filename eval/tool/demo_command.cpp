// `dome demo`: the built-in echinite with leather mesostructure through every
// stage, each run as its own process exactly as from the shell: synthetic
// capture, silhouettes and visual hull, atlas and BTF measurement, LPCA
// completion and compression, renders of reconstruction and ground truth
// under the built-in sky from a camera not in the rig, geometric error (and a
// render of the error-coloured hull), per-stage BTF error against the
// ground-truth BTF, image error, optionally a completion benchmark on the
// measured complete texels, and the report. Prints a summary table and the report's path.
#include "dome/cli/tool.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/error.h"
#include "dome/datasets/image.h"
#include "dome/datasets/ray_caster.h"
#include "dome/eval/pipeline_step.h"
#include "dome/eval/report.h"
#include "dome/render/scene.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {
namespace {

// The defaults show the toolkit at its best within about 5 minutes on two
// cores: a sparse dome over every ring (every third Bonn camera, 51 x 51
// images) at the render's own pixel footprint, every stage on its own
// defaults but for the BTF's size (--max-btf) and the completion's sample.
// --small is the quick run of before (CI): 8 rings at 128 x 96, a 128 x 128
// atlas on 5 rings of Bonn directions.
struct DemoArgs {
  cli::CommonOptions common;
  std::string output = "dome-demo";
  std::string material = "leather";
  int rings = 10, every = 3, width = 256, height = 192, captureSpp = 4;
  int hullResolution = 0, hullFaces = 0;  // 0: dome-recon hull's defaults
  int atlas = 0, layoutRings = 0;         // 0: dome-btf fit's defaults (texel size and directions from the rig)
  double maxBtfGb = 2;
  int clusters = 16, components = 8;
  std::string completionMethod = "masked-lpca";
  double completionRidge = -1;  // < 0: dome-btf complete's default
  size_t completionSample = 4096;
  int renderWidth = 256, renderHeight = 192, spp = 64;
  bool small = false;
  std::string environment;  // empty: the built-in sky (a blender-data map when present is used as a second one)
  bool completionBench = false;
};

// A novel view: between the rig's cameras, looking at the object.
json novelCamera(const DemoArgs& a) {
  double theta = 40.0 * M_PI / 180, phi = 22.0 * M_PI / 180, distance = 0.36;
  Eigen::Vector3d target(0, 0, 0.02);
  Eigen::Vector3d eye = target + distance * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                                            std::sin(theta) * std::sin(phi), std::cos(theta));
  return {{"eye", {eye.x(), eye.y(), eye.z()}}, {"target", {target.x(), target.y(), target.z()}},
          {"up", {0, 0, 1}}, {"fovY", 19.0}, {"width", a.renderWidth}, {"height", a.renderHeight}};
}

json environmentJson(const std::string& file) {
  if (!file.empty()) return {{"file", fs::absolute(file).string()}};
  return {{"sky", {{"sunElevation", 35.0}, {"sunAzimuth", 120.0}}}};
}

// Lighting for a render: an environment (json object) or, for the novel-light
// protocol, point lights (json array).
// The hull is a low-poly stand-in for a smooth surface, so its shading
// normals decide the horizon (render/README.md); the ground truth is finely
// tessellated and keeps the geometric one.
void writeScene(const fs::path& path, const fs::path& mesh, const json& material, const json& camera, const json& lighting,
                int spp, uint64_t seed, bool hull) {
  json scene{{"meshes", json::array({{{"file", fs::absolute(mesh).string()},
                                      {"material", material},
                                      {"horizon", hull ? "shading" : "geometric"}}})},
             {"camera", camera},
             {"render", {{"spp", spp}, {"maxDepth", 4}, {"seed", seed}}}};
  scene[lighting.is_array() ? "lights" : "environment"] = lighting;
  writeFileAtomically(path, scene.dump(2) + "\n");
}

// A novel light: a point light that is none of the flashes (between rings
// and azimuths, nearer than the dome), as bright at the object as a flash.
json novelLight() {
  double theta = 33.0 * M_PI / 180, phi = -64.0 * M_PI / 180, distance = 0.5;
  Eigen::Vector3d p = Eigen::Vector3d(0, 0, 0.02) +
                      distance * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
  double intensity = 2.0 * (distance * distance) / (0.65 * 0.65);
  return json::array({{{"type", "point"}, {"position", {p.x(), p.y(), p.z()}}, {"intensity", {intensity, intensity, intensity}}}});
}

// The object's pixels in a render: camera rays that hit the ground-truth surface.
void writeObjectMask(const fs::path& path, const TriangleMesh& surface, const Camera& camera) {
  RayCaster caster(surface);
  Image mask(camera.width, camera.height);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      Ray r = worldRayFromPixel(camera, {double(x), double(y)});
      float v = caster.intersect(r.origin.cast<float>(), r.direction.cast<float>()).valid() ? 1.f : 0.f;
      for (int c = 0; c < 3; ++c) mask.at(x, y)[c] = v;
    }
  writeImage(path, mask, ImageTransfer::Linear, 8);
}

void runDemoPipeline(const DemoArgs& a) {
  fs::path out = fs::absolute(a.output);
  fs::create_directories(out);
  fs::path exe = currentExecutable();
  auto withQuiet = [&](std::vector<std::string> args) {
    if (a.common.quiet) args.push_back("-q");
    return args;
  };
  std::string seed = std::to_string(a.common.seed);
  std::vector<StepResult> steps;
  auto step = [&](const std::string& name, const std::vector<std::string>& args) {
    if (!a.common.quiet) std::fprintf(stderr, "== %s\n", name.c_str());
    steps.push_back(runStep(name, exe, args));
    return steps.back().output;
  };
  fs::path capture = out / "capture", recon = out / "recon", btfDir = out / "btf", renders = out / "renders";
  for (const fs::path& d : {recon, btfDir, renders}) fs::create_directories(d);

  step("capture", withQuiet({"eval", "synth", "-o", capture.string(), "--object", "echinite", "--material", a.material,
                             "--rings", std::to_string(a.rings), "--every", std::to_string(a.every), "--width",
                             std::to_string(a.width), "--height", std::to_string(a.height), "--spp",
                             std::to_string(a.captureSpp), "--seed", seed, "--json"}));
  std::vector<std::string> hull = {"recon", "hull", capture.string(), "--out", (recon / "hull.ply").string(),
                                   "--masks-out", (recon / "masks").string(), "--json"};
  if (a.hullResolution > 0) hull.insert(hull.end(), {"--resolution", std::to_string(a.hullResolution)});
  if (a.hullFaces > 0) hull.insert(hull.end(), {"--faces", std::to_string(a.hullFaces)});
  step("hull", withQuiet(hull));
  step("geometry", withQuiet({"eval", "geom", (recon / "hull.ply").string(), (capture / "groundtruth" / "surface.ply").string(),
                    "--rig", capture.string(), "--colored-out", (recon / "hull_error.ply").string(), "--json"}));
  json camera = novelCamera(a);
  // The error-coloured hull, path traced under the sky: Lambert with its
  // colours as albedo, emitting a little of them so the map reads in shadow too.
  writeScene(renders / "hull_error.json", recon / "hull_error.ply",
             {{"type", "vertex_colors"}, {"file", (recon / "hull_error.ply").string()}, {"glow", 0.25}}, camera,
             environmentJson(a.environment), a.spp, a.common.seed, true);
  step("render-hull-error", withQuiet({"render", (renders / "hull_error.json").string(), "-o",
                                       (renders / "hull_error.exr").string(), "--png", (renders / "hull_error.png").string()}));
  std::vector<std::string> fit = {"btf", "fit", capture.string(), (recon / "hull.ply").string(), "-o",
                                  (btfDir / "measured.btf").string(), "--uv-mesh", (btfDir / "hull_uv.ply").string(),
                                  "--max-btf", std::to_string(a.maxBtfGb), "--json"};
  if (a.atlas > 0) fit.insert(fit.end(), {"--atlas", std::to_string(a.atlas)});
  if (a.layoutRings > 0) fit.insert(fit.end(), {"--rings", std::to_string(a.layoutRings)});
  step("btf-fit", withQuiet(fit));
  std::vector<std::string> complete = {"btf", "complete", (btfDir / "measured.btf").string(),
                                       (btfDir / "completed.btf").string(), "--method", a.completionMethod, "-k",
                                       std::to_string(a.clusters), "-c", std::to_string(a.components),
                                       "--sample-texels", std::to_string(a.completionSample), "--json"};
  if (a.completionRidge >= 0) complete.insert(complete.end(), {"--ridge", std::to_string(a.completionRidge)});
  step("btf-complete", withQuiet(complete));
  step("btf-compress", withQuiet({"btf", "compress", (btfDir / "completed.btf").string(), (btfDir / "lpca.btf").string(),
                        "--codec", "lpca", "-k", std::to_string(a.clusters), "-c", std::to_string(a.components),
                        "--json"}));
  // Per-stage BTF error against the ground-truth BTF (written too, for the codec benchmarks).
  std::vector<std::string> btfError = {"eval", "btf", "--capture", capture.string(), "--uv-mesh",
                                       (btfDir / "hull_uv.ply").string(), "--measured", (btfDir / "measured.btf").string(),
                                       "--completed", (btfDir / "completed.btf").string(), "--compressed",
                                       (btfDir / "lpca.btf").string(), "--truth-out", (btfDir / "truth.btf").string(),
                                       "--json"};
  if (a.completionBench) btfError.insert(btfError.end(), {"--complete-texels-out", (btfDir / "complete_texels.btf").string()});
  const json& errors = step("btf-error", withQuiet(btfError));
  if (a.completionBench) {
    // Known entries of the measured complete texels hidden (randomly, in
    // cones, and by the masks of the measurement's incomplete texels, in half
    // of them) and completed by each method; LPCA fits on the other half, so
    // k (c + 1) must fit in it.
    size_t complete = errors.contains("complete_texels") ? errors["complete_texels"]["count"].get<size_t>() : 0;
    int c = std::max(1, std::min(a.components, int(complete / 2) - 1));
    int k = std::max(1, std::min(a.clusters, int(complete / 2) / (c + 1)));
    if (complete < 8) {
      std::fprintf(stderr, "dome demo: only %zu complete texels: no completion benchmark\n", complete);
    } else {
      fs::create_directories(out / "bench");
      step("completion-bench", {"btf", "bench", "--what", "completion", "--input", (btfDir / "complete_texels.btf").string(),
                                "--masks", (btfDir / "measured.btf").string(), "-k", std::to_string(k), "-c",
                                std::to_string(c), "--seed", seed, "-q"});
      writeFileAtomically(out / "bench" / "completion.csv", steps.back().text);
    }
  }

  // Renders from a camera not in the rig, under the built-in sky (and a
  // blender-data map when one is installed).
  std::vector<std::pair<std::string, json>> environments = {{"sky", environmentJson(a.environment)}};
  fs::path extra = "/usr/share/blender/datafiles/studiolights/world/courtyard.exr";
  if (a.environment.empty() && fs::exists(extra)) environments.push_back({"courtyard", environmentJson(extra.string())});
  environments.push_back({"point", novelLight()});  // the novel-light protocol
  auto vec = [](const json& v) { return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()); };
  Camera maskCamera = render::makeLookAtCamera(vec(camera["eye"]), vec(camera["target"]), Eigen::Vector3d::UnitZ(),
                                               19.0, a.renderWidth, a.renderHeight);
  writeObjectMask(renders / "mask.png", readMesh(capture / "groundtruth" / "surface.ply"), maskCamera);
  // The ground truth under one lighting, rendered with a given seed.
  auto writeTruthScene = [&](const fs::path& path, const json& env, uint64_t seed) {
    writeScene(path, capture / "groundtruth" / "surface.ply",
               {{"type", "groundtruth"}, {"file", (capture / "groundtruth" / "material.json").string()}}, camera, env,
               a.spp, seed, false);
  };
  // `eval image` of a render against a reference over the object's pixels.
  auto compareStep = [&](const std::string& name, const fs::path& test, const fs::path& reference,
                         std::vector<std::string> extra) {
    std::vector<std::string> args{"eval", "image", test.string(), reference.string(), "--mask",
                                  (renders / "mask.png").string(), "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    step(name, args);
  };
  for (const auto& [name, env] : environments) {
    fs::path reconScene = renders / ("recon_" + name + ".json"), truthScene = renders / ("truth_" + name + ".json");
    writeScene(reconScene, btfDir / "hull_uv.ply", {{"type", "btf"}, {"file", (btfDir / "lpca.btf").string()}},
               camera, env, a.spp, a.common.seed, true);
    writeTruthScene(truthScene, env, a.common.seed);
    step("render-recon-" + name, withQuiet({"render", reconScene.string(), "-o", (renders / ("recon_" + name + ".exr")).string(),
                                            "--png", (renders / ("recon_" + name + ".png")).string()}));
    const fs::path truthImage = renders / ("truth_" + name + ".exr");
    step("render-truth-" + name, withQuiet({"render", truthScene.string(), "-o", truthImage.string(), "--png",
                                            (renders / ("truth_" + name + ".png")).string()}));
    compareStep("image-" + name, renders / ("recon_" + name + ".exr"), truthImage,
                {"--error-map", (renders / ("error_" + name + ".png")).string()});
    // The Monte Carlo noise floor at this spp: the truth against itself
    // rendered with the next seed. What the render comparison loses beyond
    // it is the pipeline's, not the sampler's.
    const fs::path noiseScene = renders / ("truth_" + name + "_next_seed.json"),
                   noiseImage = renders / ("truth_" + name + "_next_seed.exr");
    writeTruthScene(noiseScene, env, a.common.seed + 1);
    step("render-truth-next-seed-" + name, withQuiet({"render", noiseScene.string(), "-o", noiseImage.string()}));
    compareStep("noise-" + name, noiseImage, truthImage, {});
  }

  json metrics{{"format", "dome-demo-metrics"}, {"version", 1}, {"steps", json::array()}};
  for (const StepResult& s : steps)
    metrics["steps"].push_back({{"name", s.name},
                                {"arguments", s.arguments},
                                {"seconds", s.seconds},
                                {"cpu_seconds", s.cpuSeconds},
                                {"peak_memory_mb", s.peakMemoryMb},
                                {"output", s.output}});
  metrics["environments"] = json::array();
  for (const auto& e : environments) metrics["environments"].push_back(e.first);
  writeFileAtomically(out / "metrics.json", metrics.dump(2) + "\n");
  fs::path report = writeReport(out);
  printDemoSummary(metrics, stdout);
  std::printf("report: %s\n", report.string().c_str());
}

}  // namespace

}  // namespace dome::eval

int runDemo(int argc, char** argv) {
  using namespace dome;
  auto a = std::make_shared<eval::DemoArgs>();
  CLI::App app("Run the whole pipeline on the built-in echinite with leather mesostructure: synthetic capture, "
               "visual hull, BTF measurement, LPCA completion and compression, renders, evaluation, report",
               "dome demo");
  cli::configureApp(app);
  app.add_option("-o,--output", a->output, "Folder for everything the demo writes");
  app.add_option("--material", a->material, "Mesostructure of the echinite: leather, fabric, wood or plain");
  app.add_flag("--small", a->small,
               "The quick run (CI): 8 rings at 128 x 96 and 1 spp, a 128^3 hull of 20000 faces, a 128 x 128 atlas on "
               "5 rings of Bonn directions, the paper's completion; options given beside it still apply");
  app.add_option("--rings", a->rings, "Rings of the Bonn dome to capture with")->check(CLI::Range(2, 10));
  app.add_option("--every", a->every, "Of their directions, every K-th camera (and its flash)")->check(dome::cli::positive());
  app.add_option("--width", a->width, "Capture image width")->check(dome::cli::positive());
  app.add_option("--height", a->height, "Capture image height")->check(dome::cli::positive());
  app.add_option("--capture-spp", a->captureSpp, "Samples per capture pixel")->check(dome::cli::positive());
  app.add_option("--hull-resolution", a->hullResolution, "Voxels along the hull grid's longest side (0: dome-recon's default)");
  app.add_option("--hull-faces", a->hullFaces, "Decimate the hull to this many triangles (0: keep all)");
  app.add_option("--atlas", a->atlas, "BTF atlas resolution (texels a side; 0: the texel size from the rig)");
  app.add_option("--max-btf", a->maxBtfGb, "dome-btf fit --max-btf: the raw BTF's size bound (GB)")->check(dome::cli::positive());
  app.add_option("--layout-rings", a->layoutRings,
                 "Common BTF directions: the first N rings of the Bonn layout (0: the rig's own directions)")
      ->check(CLI::Range(0, 10));
  app.add_option("-k,--clusters", a->clusters, "LPCA clusters");
  app.add_option("-c,--components", a->components, "LPCA components per cluster");
  app.add_option("--completion-method", a->completionMethod, "dome-btf complete --method")
      ->check(CLI::IsMember({"masked-lpca", "masked-pca", "paper", "lpca", "nearest", "mean", "zero"}));
  app.add_option("--completion-ridge", a->completionRidge,
                 "Ridge weight of the completion (dome-btf complete --ridge; negative: its default)");
  app.add_option("--completion-sample", a->completionSample, "dome-btf complete --sample-texels")
      ->check(dome::cli::positive());
  app.add_option("--render-width", a->renderWidth, "Render width");
  app.add_option("--render-height", a->renderHeight, "Render height");
  app.add_option("--spp", a->spp, "Render samples per pixel");
  app.add_option("--env", a->environment, "Environment map for the renders (default: the built-in sky)");
  app.add_flag("--completion-bench", a->completionBench,
               "Also benchmark completion on the measured complete texels (known entries hidden, every method; "
               "bench/completion.csv, plotted in the report)");
  cli::addSeedOption(app, a->common);
  cli::addQuietOption(app, a->common);
  app.callback([a, &app] {
    if (a->small) {
      // The quick run's sizes, where no option says otherwise.
      auto preset = [&](const char* option, auto& field, auto value) {
        if (app.get_option(option)->count() == 0) field = value;
      };
      preset("--rings", a->rings, 8);
      preset("--every", a->every, 1);
      preset("--width", a->width, 128);
      preset("--height", a->height, 96);
      preset("--capture-spp", a->captureSpp, 1);
      preset("--hull-resolution", a->hullResolution, 128);
      preset("--hull-faces", a->hullFaces, 20000);
      preset("--atlas", a->atlas, 128);
      preset("--layout-rings", a->layoutRings, 5);
      preset("--completion-method", a->completionMethod, std::string("paper"));
      preset("--completion-ridge", a->completionRidge, 0.1);
      preset("--spp", a->spp, 32);
    }
    eval::runDemoPipeline(*a);
  });
  return cli::runApp(app, argc, argv);
}
