#include "dome/eval/synthetic_capture.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "dome/eval/ground_truth_material.h"
#include "dome/render/integrator.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {
namespace {

using render::RGB;
using render::Vec3;

json v3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

Eigen::Vector2d samplePosition(int x, int y, int s, int spp, uint64_t seed, int cameraId, size_t pixel) {
  if (spp == 1) return {double(x), double(y)};
  Rng rng(hashSeed(seed, uint64_t(cameraId) + 1, pixel), uint64_t(s));
  double jx = rng.uniformDouble(), jy = rng.uniformDouble();
  int k = int(std::lround(std::sqrt(double(spp))));
  if (k * k == spp) {
    jx = (s % k + jx) / k;
    jy = (s / k + jy) / k;
  }
  return {x - 0.5 + jx, y - 0.5 + jy};
}

// One camera sample: the primary hit and, with interreflection, one sampled
// bounce, each with the rough plastic the ground truth has at that point.
struct CameraSample {
  std::optional<render::SurfaceInteraction> hit, bounce;
  Vec3 wo, bounceWo;
  std::optional<render::RoughPlasticMaterial> material, bounceMaterial;
  RGB bounceWeight = RGB::Zero();
};

const GroundTruthMaterial* groundTruthMaterialOf(const render::SurfaceInteraction& si) {
  return dynamic_cast<const GroundTruthMaterial*>(si.material);
}

// Replace the mesh's material by the rough plastic it has at this point, so
// that each light's shading reuses the procedural texture evaluated once.
void bindLocalMaterial(render::SurfaceInteraction& si, std::optional<render::RoughPlasticMaterial>& slot) {
  if (const GroundTruthMaterial* gt = groundTruthMaterialOf(si)) {
    slot.emplace(gt->lobesAt(si.shadingPoint()));
    si.material = &*slot;
  }
}

}  // namespace

Eigen::Vector2d captureSamplePosition(int x, int y, int s, int spp, uint64_t seed, int cameraId) {
  // The pixel index is y * (a width that does not matter here): use x and y directly.
  return samplePosition(x, y, s, spp, seed, cameraId, (uint64_t(y) << 32) | uint64_t(x));
}

GroundTruth makeGroundTruth(const SynthSpec& spec) {
  GroundTruth truth;
  truth.material = spec.material;
  double maxEdge = spec.material.kind == MesoMaterial::Kind::Plain ? 0.0 : spec.material.featureSize();
  truth.base = makeGroundTruthObject(spec.object, maxEdge);
  assignSurfaceUvs(truth.base, truth.base, spec.material);
  if (spec.displaced && spec.material.maxHeight() > 0) {
    truth.surface = displaceMesh(truth.base, spec.material);
    truth.surface.uvs = truth.base.uvs;
  } else {
    truth.surface = truth.base;
  }

  DomeRigSpec rigSpec;
  rigSpec.directions = bonnDomeDirections(spec.rings);
  rigSpec.radius = spec.radius;
  rigSpec.target = spec.target;
  rigSpec.width = spec.width;
  rigSpec.height = spec.height;
  rigSpec.flashOffset = spec.flashOffset;
  rigSpec.flashIntensity = spec.flashIntensity;
  rigSpec.name = spec.name;
  rigSpec.focalPx = spec.focalPx;
  if (rigSpec.focalPx <= 0) {
    double r = 0;
    for (const auto& p : truth.surface.positions) r = std::max(r, (p.cast<double>() - spec.target).norm());
    if (!(r < spec.radius)) throw InputError("the object (radius " + std::to_string(r) + " m) does not fit in the dome");
    rigSpec.focalPx = 0.4 * std::min(spec.width, spec.height) * std::sqrt(spec.radius * spec.radius - r * r) / r;
  }
  truth.rig = buildDomeRig(rigSpec);
  truth.rig.images.pattern = "images/c{camera:03}/l{light:03}" + spec.sensor.fileExtension();
  truth.rig.images.encoding = spec.sensor.srgbEncoded() ? Encoding::Srgb : Encoding::Linear;
  truth.rig.images.scale = 1.0 / spec.sensor.exposure;
  truth.parameters = jsonFromSynthSpec(spec);
  truth.parameters["focal_px_used"] = rigSpec.focalPx;
  return truth;
}

void writeGroundTruth(const GroundTruth& truth, const fs::path& folder) {
  fs::create_directories(folder);
  writePly(folder / "base.ply", truth.base);
  writePly(folder / "surface.ply", truth.surface);
  json material = jsonFromMesoMaterial(truth.material);
  material["svbrdf_evaluated_at"] = "world position on surface.ply";
  writeFileAtomically(folder / "material.json", material.dump(2) + "\n");
  writeFileAtomically(folder / "generator.json", truth.parameters.dump(2) + "\n");
}

GroundTruth readGroundTruth(const fs::path& captureFolder) {
  fs::path folder = captureFolder / "groundtruth";
  if (!fs::is_directory(folder)) throw InputError(folder.string() + ": no ground truth (not a synthetic capture)");
  GroundTruth truth;
  truth.rig = readCapture(captureFolder, {false}).rig;
  truth.base = readMesh(folder / "base.ply");
  truth.surface = readMesh(folder / "surface.ply");
  fs::path materialFile = folder / "material.json";
  json material;
  try {
    material = json::parse(readFile(materialFile));
  } catch (const json::parse_error& e) {
    throw InputError(materialFile.string() + ": not valid JSON: " + e.what());
  }
  truth.material = mesoMaterialFromJson(material, materialFile.string());
  fs::path generator = folder / "generator.json";
  if (fs::exists(generator)) truth.parameters = json::parse(readFile(generator), nullptr, false);
  return truth;
}

std::unique_ptr<render::Scene> makeGroundTruthScene(const GroundTruth& truth) {
  auto scene = std::make_unique<render::Scene>();
  scene->addMesh(truth.surface, std::make_shared<GroundTruthMaterial>(truth.material), render::NormalMode::FromMesh);
  scene->commit();
  return scene;
}

CaptureRenderer::CaptureRenderer(const render::Scene& scene, const SynthSpec& spec) : scene_(scene), spec_(spec) {}

std::vector<Image> CaptureRenderer::renderCamera(const Camera& camera, const std::vector<const Light*>& lights) const {
  const int w = camera.width, h = camera.height, spp = std::max(1, spec_.samplesPerPixel);
  std::vector<CameraSample> samples(size_t(w) * h * spp);
  uint64_t rays = 0;
  // Camera rays: traced once, shared by every light.
  #pragma omp parallel for schedule(dynamic, 2) reduction(+ : rays)
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      size_t pixel = size_t(y) * w + x;
      for (int s = 0; s < spp; ++s) {
        CameraSample& cs = samples[pixel * spp + size_t(s)];
        Ray ray = worldRayFromPixel(camera, captureSamplePosition(x, y, s, spp, spec_.seed, camera.id));
        Vec3 o = ray.origin.cast<float>(), d = ray.direction.cast<float>();
        ++rays;
        cs.hit = scene_.intersect(o, d);
        if (!cs.hit) continue;
        cs.wo = -d;
        bindLocalMaterial(*cs.hit, cs.material);
        if (!spec_.interreflection) continue;
        // One bounce, sampled from the material at the primary hit; it is
        // the same for every light, so shared too.
        render::SurfaceInteraction faced = *cs.hit;
        render::faceForward(faced, cs.wo);
        Rng rng(hashSeed(spec_.seed, uint64_t(camera.id) + 1, pixel), uint64_t(s) + (1ull << 32));
        render::Vec2 u2(rng.uniformFloat(), rng.uniformFloat());
        float uc = rng.uniformFloat();
        auto bs = faced.material->sample(faced.shadingPoint(), faced.shading.toLocal(cs.wo), u2, uc);
        if (!bs || bs->pdf <= 0 || (bs->flags & render::kBsdfSpecular)) continue;
        Vec3 wi = faced.shading.fromLocal(bs->wi);
        if (faced.geometricNormal.dot(wi) <= 0) continue;
        ++rays;
        cs.bounce = scene_.intersect(scene_.spawnOrigin(faced, wi), wi);
        if (!cs.bounce) continue;
        cs.bounceWo = -wi;
        cs.bounceWeight = bs->value;
        bindLocalMaterial(*cs.bounce, cs.bounceMaterial);
      }
    }

  // Faced interactions and their shadow-ray origins, once per hit: every
  // light in front of a surface point leaves from the same lifted origin
  // (Scene::spawnOrigin depends on the direction only through its side).
  struct Shading {
    render::SurfaceInteraction si;  // faced toward wo
    Vec3 woLocal, origin;
  };
  auto prepare = [&](const render::SurfaceInteraction& raw, const Vec3& wo) {
    Shading sh{raw, Vec3::Zero(), Vec3::Zero()};
    render::faceForward(sh.si, wo);
    sh.woLocal = sh.si.shading.toLocal(wo);
    sh.origin = scene_.spawnOrigin(sh.si, sh.si.geometricNormal);
    return sh;
  };
  std::vector<std::optional<Shading>> primary(samples.size()), secondary(samples.size());
  #pragma omp parallel for schedule(static)
  for (long i = 0; i < long(samples.size()); ++i) {
    const CameraSample& cs = samples[size_t(i)];
    if (cs.hit && cs.hit->material->flags() != render::kBsdfSpecular) primary[size_t(i)] = prepare(*cs.hit, cs.wo);
    if (cs.bounce && cs.bounce->material->flags() != render::kBsdfSpecular)
      secondary[size_t(i)] = prepare(*cs.bounce, cs.bounceWo);
  }
  // One delta light at a prepared point: the arithmetic of render::directLighting
  // (so re-rendering through it is bit-exact), with the cached origin.
  auto shade = [&](const Shading& sh, const Light& light, uint64_t& traced) -> RGB {
    const render::SurfaceInteraction& si = sh.si;
    Vec3 wi;
    RGB incident;
    float tMax = std::numeric_limits<float>::infinity();
    if (light.type == Light::Type::Point) {
      Vec3 target = light.position.cast<float>();
      Vec3 toLight = target - si.position;
      float dist2 = toLight.squaredNorm();
      if (!(dist2 > 0)) return RGB::Zero();
      wi = toLight / std::sqrt(dist2);
      incident = light.intensity.cast<float>().array() / dist2;
      if (si.geometricNormal.dot(wi) <= 0) return RGB::Zero();
      RGB f = si.material->evaluate(si.shadingPoint(), sh.woLocal, si.shading.toLocal(wi));
      if (!(f[0] > 0 || f[1] > 0 || f[2] > 0)) return RGB::Zero();
      Vec3 d = target - sh.origin;
      float dist = d.norm();
      if (!(dist > 0)) return RGB(f * incident);
      ++traced;
      return scene_.occluded(sh.origin, d / dist, dist * (1 - 1e-4f)) ? RGB::Zero() : RGB(f * incident);
    }
    wi = light.direction.cast<float>().normalized();
    incident = light.irradiance.cast<float>().array();
    if (si.geometricNormal.dot(wi) <= 0) return RGB::Zero();
    RGB f = si.material->evaluate(si.shadingPoint(), sh.woLocal, si.shading.toLocal(wi));
    if (!(f[0] > 0 || f[1] > 0 || f[2] > 0)) return RGB::Zero();
    ++traced;
    return scene_.occluded(sh.origin, wi, tMax) ? RGB::Zero() : RGB(f * incident);
  };

  // Pixel by pixel, all lights at once: the shadow rays of one point leave
  // from one origin one after another, as coherent as rays can be.
  const size_t nl = lights.size();
  std::vector<Image> images(nl);
  for (Image& image : images) image = Image(w, h);
  const float weight = 1.f / float(spp);
  uint64_t shadowRays = 0;
  #pragma omp parallel for schedule(dynamic, 2) reduction(+ : shadowRays)
  for (int y = 0; y < h; ++y) {
    std::vector<RGB> sum(nl);
    for (int x = 0; x < w; ++x) {
      size_t pixel = size_t(y) * w + x;
      std::fill(sum.begin(), sum.end(), RGB::Zero());
      bool any = false;
      for (int s = 0; s < spp; ++s) {
        size_t i = pixel * spp + size_t(s);
        if (!samples[i].hit) continue;
        any = true;
        const std::optional<Shading>& p = primary[i];
        const std::optional<Shading>& b = secondary[i];
        for (size_t l = 0; l < nl; ++l) {
          RGB L = p ? shade(*p, *lights[l], shadowRays) : RGB::Zero();
          if (samples[i].bounce) L += samples[i].bounceWeight * (b ? shade(*b, *lights[l], shadowRays) : RGB::Zero());
          sum[l] += L;
        }
      }
      if (!any) continue;
      for (size_t l = 0; l < nl; ++l) {
        float* out = images[l].at(x, y);
        for (int c = 0; c < 3; ++c) out[c] = sum[l][c] * weight;
      }
    }
  }
  // Camera and bounce rays, and the shadow rays actually traced.
  rays_ += rays + shadowRays;
  return images;
}

std::vector<std::pair<int, int>> selectedPairs(const SynthSpec& spec, const Rig& rig) {
  std::vector<std::pair<int, int>> pairs;
  switch (spec.pairs) {
    case SynthSpec::Pairs::Diagonal:
      for (const Camera& c : rig.cameras)
        if (c.flash) pairs.push_back({c.id, *c.flash});
      break;
    case SynthSpec::Pairs::All:
      for (const Camera& c : rig.cameras)
        for (const Light& l : rig.lights) pairs.push_back({c.id, l.id});
      break;
    case SynthSpec::Pairs::List:
      for (auto [c, l] : spec.pairList) {
        if (rig.cameraIndex(c) < 0) throw InputError("pair list: no camera " + std::to_string(c) + " in the rig");
        if (rig.lightIndex(l) < 0) throw InputError("pair list: no light " + std::to_string(l) + " in the rig");
        pairs.push_back({c, l});
      }
      break;
  }
  return pairs;
}

SynthResult writeSyntheticCapture(const SynthSpec& spec, const fs::path& folder, ProgressBar* progress) {
  auto start = std::chrono::steady_clock::now();
  GroundTruth truth = makeGroundTruth(spec);
  std::vector<std::pair<int, int>> pairs = selectedPairs(spec, truth.rig);
  if (fs::exists(folder / "rig.json")) fs::remove(folder / "rig.json");  // incomplete until written again
  fs::create_directories(folder);
  writeGroundTruth(truth, folder / "groundtruth");
  std::unique_ptr<render::Scene> scene = makeGroundTruthScene(truth);
  CaptureRenderer renderer(*scene, spec);
  Capture capture{folder, truth.rig};

  std::map<int, std::vector<int>> lightsOf;  // camera id -> light ids, in the order asked
  for (auto [c, l] : pairs) lightsOf[c].push_back(l);
  SynthResult result;
  for (const auto& [cameraId, lightIds] : lightsOf) {
    std::vector<const Light*> lights;
    for (int id : lightIds) lights.push_back(&truth.rig.light(id));
    std::vector<Image> images = renderer.renderCamera(truth.rig.camera(cameraId), lights);
    #pragma omp parallel for schedule(dynamic, 1)
    for (size_t l = 0; l < images.size(); ++l) {
      Image& image = images[l];
      if (!spec.sensor.isIdentity())
        applySensor(spec.sensor, image, spec.seed, (uint64_t(cameraId) << 20) + uint64_t(lightIds[l]));
      fs::path path = capture.imagePath(cameraId, lightIds[l]);
      fs::create_directories(path.parent_path());
      switch (spec.sensor.quantisation) {
        case SensorModel::Quantisation::None: writeExr(path, image, {spec.halfFloat, "zip"}); break;
        case SensorModel::Quantisation::Srgb8: writeImage(path, image, ImageTransfer::Srgb, 8); break;
        case SensorModel::Quantisation::Linear16: writeImage(path, image, ImageTransfer::Linear, 16); break;
      }
      advance(progress);
    }
    result.images += images.size();
  }
  json extra{{"generator", "dome-eval synth"}, {"groundtruth", "groundtruth/"}};
  writeRig(folder, truth.rig, extra);
  result.rays = renderer.raysTraced();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

json jsonFromSynthSpec(const SynthSpec& spec) {
  json pairs = json::array();
  for (auto [c, l] : spec.pairList) pairs.push_back({c, l});
  const char* pairMode = spec.pairs == SynthSpec::Pairs::Diagonal ? "diagonal"
                         : spec.pairs == SynthSpec::Pairs::All    ? "all"
                                                                  : "list";
  const char* quantisation = spec.sensor.quantisation == SensorModel::Quantisation::None     ? "none"
                             : spec.sensor.quantisation == SensorModel::Quantisation::Srgb8 ? "srgb8"
                                                                                            : "linear16";
  return {{"object", jsonFromObjectSpec(spec.object)},
          {"material", jsonFromMesoMaterial(spec.material)},
          {"displaced", spec.displaced},
          {"rings", spec.rings},
          {"radius", spec.radius},
          {"target", v3(spec.target)},
          {"width", spec.width},
          {"height", spec.height},
          {"focal_px", spec.focalPx},
          {"flash_offset", spec.flashOffset},
          {"flash_intensity", v3(spec.flashIntensity)},
          {"pairs", pairMode},
          {"pair_list", pairs},
          {"samples_per_pixel", spec.samplesPerPixel},
          {"interreflection", spec.interreflection},
          {"sensor",
           {{"exposure", spec.sensor.exposure},
            {"noise", spec.sensor.noise},
            {"full_well_electrons", spec.sensor.fullWellElectrons},
            {"read_noise", spec.sensor.readNoise},
            {"quantisation", quantisation}}},
          {"half_float", spec.halfFloat},
          {"seed", spec.seed},
          {"name", spec.name}};
}

}  // namespace dome::eval
