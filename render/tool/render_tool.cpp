// dome-render: render a scene file, or a mesh from options alone, to a linear
// EXR (with AOV layers) and optionally a tone-mapped PNG.
#include "dome/cli/tool.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/error.h"
#include "dome/datasets/mesh.h"
#include "dome/render/integrator.h"
#include "dome/render/materials.h"
#include "dome/render/scene_file.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>

namespace {

using namespace dome;
using namespace dome::render;

struct Options {
  std::string scene, mesh, material = "lambert", env, rig, output = "render.exr", png, filter, sampler;
  std::vector<double> albedo{0.8, 0.8, 0.8}, f0{1, 1, 1}, eye, target, up{0, 0, 1}, rotate{0, 0, 0};
  std::string normals = "mesh";
  double roughness = 0.3, envRotation = 0, envScale = 1, fov = 40, exposure = 0, timeLimit = -1, constant = -1;
  int cameraId = -1, spp = 0, maxDepth = -1;
  // 0: the scene's. 64-bit so that 2^31 gets the range message, not a conversion error.
  int64_t width = 0, height = 0;
  bool sky = false, half = false, noAovs = false, filmic = false;
  bool seedGiven = false;  // --seed on the command line: it overrides the scene file's
};

std::vector<double> need3(const std::vector<double>& v, const std::string& name) {
  if (v.size() != 3) throw InputError("--" + name + " needs three numbers");
  return v;
}

void run(const Options& o, const cli::CommonOptions& common) {
  cli::applyThreads(common);
  SceneFile sf;
  if (!o.scene.empty()) {
    if (!o.mesh.empty()) throw InputError("give a scene file or --mesh, not both");
    sf = loadSceneFile(o.scene);
  } else {
    if (o.mesh.empty()) throw InputError("nothing to render: give a scene file or --mesh");
    nlohmann::json j;
    nlohmann::json m{{"type", o.material}};
    auto a = need3(o.albedo, "albedo"), f = need3(o.f0, "f0");
    if (o.material == "lambert" || o.material == "plastic") m["albedo"] = a;
    if (o.material == "conductor") m["f0"] = f;
    if (o.material != "lambert") m["roughness"] = o.roughness;
    j["meshes"] = nlohmann::json::array({{{"file", o.mesh}, {"material", m}, {"normals", o.normals},
                                          {"rotate", need3(o.rotate, "rotate")}}});
    if (!o.env.empty()) j["environment"] = {{"file", o.env}, {"rotation", o.envRotation}, {"scale", o.envScale}};
    else if (o.constant >= 0) j["environment"] = {{"constant", o.constant}};
    else j["environment"] = {{"sky", nlohmann::json::object()}, {"rotation", o.envRotation}, {"scale", o.envScale}};
    // A placeholder camera, replaced below.
    j["camera"] = {{"eye", {0, -1, 0}}, {"width", 8}, {"height", 8}};
    sf = sceneFromJson(j, ".", "options");
  }
  // Camera options override the file's.
  int width = o.width > 0 ? int(o.width) : (o.scene.empty() ? 512 : sf.camera.width);
  int height = o.height > 0 ? int(o.height) : (o.scene.empty() ? 384 : sf.camera.height);
  if (!o.rig.empty()) {
    if (o.cameraId < 0) throw InputError("--rig needs --camera-id");
    Capture capture = readCapture(o.rig, {false});
    sf.camera = capture.rig.camera(o.cameraId);
  } else if (!o.eye.empty() || o.scene.empty()) {
    Eigen::AlignedBox3f box = sf.scene->bounds();
    Eigen::Vector3d center = box.center().cast<double>();
    Eigen::Vector3d target = o.target.empty() ? center : Eigen::Vector3d(need3(o.target, "target").data());
    Eigen::Vector3d eye;
    if (!o.eye.empty()) {
      eye = Eigen::Vector3d(need3(o.eye, "eye").data());
    } else {
      // Frame the bounding sphere from the -y side, a little above.
      double r = 0.5 * box.diagonal().norm();
      double dist = r / std::sin(0.5 * o.fov * M_PI / 180) * 1.1;
      eye = target + dist * Eigen::Vector3d(0, -0.94, 0.34).normalized();
    }
    const Eigen::Vector3d up(need3(o.up, "up").data());
    const std::string problem = lookAtProblem(eye, target, up, o.fov);
    if (!problem.empty()) throw InputError("camera options (--eye, --target, --up, --fov): " + problem);
    sf.camera = makeLookAtCamera(eye, target, up, o.fov, width, height);
  } else if (o.width > 0 || o.height > 0) {
    // Rescale the file's camera to the requested resolution.
    double sx = double(width) / sf.camera.width, sy = double(height) / sf.camera.height;
    sf.camera.K.row(0) *= sx, sf.camera.K.row(1) *= sy;
    sf.camera.K(0, 2) = (sf.camera.K(0, 2) + 0.5) * sx - 0.5, sf.camera.K(1, 2) = (sf.camera.K(1, 2) + 0.5) * sy - 0.5;
    sf.camera.width = width, sf.camera.height = height;
  }
  RenderSettings s = sf.settings;
  if (o.spp > 0) s.samplesPerPixel = o.spp;
  if (o.maxDepth >= 0) s.maxDepth = o.maxDepth;
  if (o.timeLimit >= 0) s.timeLimitSeconds = o.timeLimit;
  if (!o.filter.empty()) s.filter = pixelFilterFromName(o.filter);
  if (!o.sampler.empty()) s.sampler = o.sampler == "sobol" ? SamplerType::Sobol : SamplerType::Independent;
  if (o.seedGiven || o.scene.empty()) s.seed = common.seed;
  s.aovs = !o.noAovs;
  ProgressBar bar("render", size_t(sf.camera.width) * sf.camera.height * s.samplesPerPixel, common.quiet);
  RenderStats stats;
  Film film = dome::render::render(*sf.scene, sf.camera, s, &bar, &stats);
  bar.finish();
  writeFilmExr(o.output, film, {o.half, !o.noAovs});
  if (!o.png.empty()) writeFilmPng(o.png, film.color, {float(o.exposure), o.filmic ? ToneCurve::Filmic : ToneCurve::Clamp});
  double raysPerSecond = stats.seconds > 0 ? double(stats.rays) / stats.seconds : 0;
  if (common.json) {
    nlohmann::json r{{"output", o.output}, {"width", film.width}, {"height", film.height},
                     {"spp", stats.samplesPerPixel}, {"seconds", stats.seconds}, {"rays", stats.rays},
                     {"raysPerSecond", raysPerSecond}};
    if (!o.png.empty()) r["png"] = o.png;
    std::cout << r.dump(2) << "\n";
  } else {
    std::cout << o.output << ": " << film.width << "x" << film.height << ", " << stats.samplesPerPixel << " spp, "
              << stats.seconds << " s, " << raysPerSecond / 1e6 << " Mrays/s\n";
  }
}

}  // namespace

// Material types other stages add to scene files: "btf" (btf/) and
// "groundtruth" (eval/, the synthetic captures' materials).
#ifdef DOME_RENDER_WITH_BTF
#include "dome/btf/btf_material.h"
#endif
#ifdef DOME_RENDER_WITH_GROUND_TRUTH
#include "dome/eval/ground_truth_material.h"
#endif

int runRenderTool(int argc, char** argv) {
#ifdef DOME_RENDER_WITH_BTF
  dome::btf::registerBtfMaterialType();
#endif
#ifdef DOME_RENDER_WITH_GROUND_TRUTH
  dome::eval::registerGroundTruthMaterialType();
#endif
  CLI::App app{"Render a scene file (JSON, see render/README.md), or a mesh from options alone, with the Embree path tracer.",
               "dome-render"};
  dome::cli::configureApp(app);
  Options o;
  dome::cli::CommonOptions common;
  app.add_option("scene", o.scene, "Scene file (JSON)");
  app.add_option("--mesh", o.mesh, "Mesh to render without a scene file (PLY/OBJ/OFF)");
  app.add_option("--material", o.material, "Material for --mesh")->check(CLI::IsMember({"lambert", "conductor", "plastic"}))->capture_default_str();
  app.add_option("--albedo", o.albedo, "Diffuse albedo (lambert, plastic)")->expected(3)->capture_default_str();
  app.add_option("--f0", o.f0, "Conductor reflectance at normal incidence (Schlick)")->expected(3)->capture_default_str();
  app.add_option("--roughness", o.roughness, "Perceptual roughness (alpha = r^2) of conductor and plastic")->capture_default_str();
  app.add_option("--rotate", o.rotate, "Rotate --mesh by Euler angles about x, y, z (degrees; 90 0 0 turns y-up into z-up)")->expected(3)->capture_default_str();
  app.add_option("--normals", o.normals, "Shading normals of --mesh: mesh (from the file, flat if none), flat, smooth")->check(CLI::IsMember({"mesh", "flat", "smooth"}))->capture_default_str();
  app.add_option("--env", o.env, "Lat-long environment map (EXR/HDR); default: the built-in sky");
  app.add_option("--constant-env", o.constant, "Constant environment radiance instead of a map");
  app.add_option("--env-rotation", o.envRotation, "Environment rotation about +z, degrees")->capture_default_str();
  app.add_option("--env-scale", o.envScale, "Environment radiance scale")->capture_default_str();
  app.add_option("--rig", o.rig, "Capture folder whose camera to render from (with --camera-id)");
  app.add_option("--camera-id", o.cameraId, "Camera id in --rig");
  app.add_option("--eye", o.eye, "Look-at camera position (default: framing the scene)")->expected(3);
  app.add_option("--target", o.target, "Look-at target (default: the scene's centre)")->expected(3);
  app.add_option("--up", o.up, "Look-at up vector")->expected(3)->capture_default_str();
  app.add_option("--fov", o.fov, "Look-at vertical field of view, degrees")->capture_default_str();
  app.add_option("--width", o.width, "Image width (default: the scene's, or 512)")->check(CLI::Range(int64_t(1), int64_t(kMaxImageSide)));
  app.add_option("--height", o.height, "Image height (default: the scene's, or 384)")->check(CLI::Range(int64_t(1), int64_t(kMaxImageSide)));
  app.add_option("--spp", o.spp, "Samples per pixel (default: the scene's, or 64)");
  app.add_option("--max-depth", o.maxDepth, "Path vertices; 1 = direct lighting (default: the scene's, or 8)");
  app.add_option("--time-limit", o.timeLimit, "Stop after this many seconds (not deterministic)");
  app.add_option("--filter", o.filter, "Pixel filter: box, gaussian, blackman-harris (default: the scene's, or blackman-harris)");
  app.add_option("--sampler", o.sampler, "sobol (Owen-scrambled, stratified) or independent (default: the scene's, or sobol)")->check(CLI::IsMember({"sobol", "independent"}));
  app.add_option("-o,--output", o.output, "Linear EXR output")->capture_default_str();
  app.add_flag("--half", o.half, "Write half floats instead of float");
  app.add_flag("--no-aovs", o.noAovs, "Leave out the albedo, normal, depth and variance layers");
  app.add_option("--png", o.png, "Also write a tone-mapped 8-bit sRGB PNG");
  app.add_option("--exposure", o.exposure, "PNG exposure, stops")->capture_default_str();
  app.add_flag("--filmic", o.filmic, "PNG: filmic curve instead of clipping");
  dome::cli::addQuietOption(app, common);
  dome::cli::addJsonOption(app, common);
  dome::cli::addSeedOption(app, common);
  CLI::Option* seed = app.get_option("--seed");
  seed->description("Random seed: same inputs and seed give identical outputs (default: the scene's, or 1)");
  dome::cli::addThreadsOption(app, common);
  app.callback([&] {
    o.seedGiven = seed->count() > 0;
    run(o, common);
  });
  return dome::cli::runApp(app, argc, argv);
}
