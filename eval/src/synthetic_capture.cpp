#include "dome/eval/synthetic_capture.h"

#include "capture_shading.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/random.h"
#include "dome/eval/ground_truth_material.h"
#include "dome/render/integrator.h"
#include "dome/render/sampling.h"

#include <omp.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <limits>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {

std::vector<Eigen::Vector3d> synthDirections(const SynthSpec& spec) {
  std::vector<Eigen::Vector3d> all = bonnDomeDirections(spec.rings), out;
  for (size_t i = 0; i < all.size(); i += size_t(std::max(1, spec.every))) out.push_back(all[i]);
  return out;
}

namespace {

using render::RGB;
using render::Vec3;
using capture::DeltaLight;
using capture::LightLanes;
using capture::ShadePoint;
using capture::deltaLightOf;
using capture::prepareShadePoint;
using capture::shadeAllLights;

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
  rigSpec.directions = synthDirections(spec);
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
  json material = readJsonFile(materialFile);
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

namespace {

// Copy floats to memory that is not read again soon: non-temporal stores on
// x86 (16-byte aligned blocks; the ragged ends stored normally).
void streamFloats(float* dst, const float* src, size_t n) {
#if defined(__SSE2__)
  size_t i = 0;
  while (i < n && (reinterpret_cast<uintptr_t>(dst + i) & 15)) dst[i] = src[i], ++i;
  for (; i + 4 <= n; i += 4) _mm_stream_ps(dst + i, _mm_loadu_ps(src + i));
  for (; i < n; ++i) dst[i] = src[i];
#else
  std::memcpy(dst, src, n * sizeof(float));
#endif
}
// Non-temporal stores are weakly ordered: fence them before others read the images.
void finishStreaming() {
#if defined(__SSE2__)
  _mm_sfence();
#endif
}

}  // namespace

CaptureRenderer::CaptureRenderer(const render::Scene& scene, const SynthSpec& spec) : scene_(scene), spec_(spec) {}

std::vector<Image> CaptureRenderer::renderCamera(const Camera& camera, const std::vector<const Light*>& lights) const {
  std::vector<Image> images;
  renderCamera(camera, lights, images);
  return images;
}

void CaptureRenderer::renderCamera(const Camera& camera, const std::vector<const Light*>& lights,
                                   std::vector<Image>& images) const {
  const int w = camera.width, h = camera.height, spp = std::max(1, spec_.samplesPerPixel);
  const size_t count = size_t(w) * h * spp;
  // Per camera sample: whether its ray hit, and its prepared primary point and
  // bounce (indices into its row's points; -1 none, -2 a bounce hit with no
  // point to shade), the bounce's weight.
  std::vector<char> hit(count, 0);
  std::vector<int> primary(count, -1), secondary(count, -1);
  std::vector<RGB> bounceWeight(spec_.interreflection ? count : 0, RGB::Zero());
  // Prepared points, row by row: the thread that traces a row appends them;
  // the light phase, also row by row, reads them there.
  std::vector<std::vector<ShadePoint>> rowPoints(static_cast<size_t>(h));
  uint64_t rays = 0;
  // Camera rays: traced once, shared by every light.
  #pragma omp parallel for schedule(dynamic, 2) reduction(+ : rays)
  for (int y = 0; y < h; ++y) {
    std::vector<ShadePoint>& points = rowPoints[size_t(y)];
    for (int x = 0; x < w; ++x) {
      size_t pixel = size_t(y) * w + x;
      for (int s = 0; s < spp; ++s) {
        size_t i = pixel * spp + size_t(s);
        Ray ray = worldRayFromPixel(camera, captureSamplePosition(x, y, s, spp, spec_.seed, camera.id));
        Vec3 o = ray.origin.cast<float>(), d = ray.direction.cast<float>();
        ++rays;
        std::optional<render::SurfaceInteraction> first = scene_.intersect(o, d);
        if (!first) continue;
        hit[i] = 1;
        Vec3 wo = -d;
        ShadePoint p;
        if (prepareShadePoint(scene_, *first, wo, p)) {
          primary[i] = int(points.size());
          points.push_back(p);
        }
        if (!spec_.interreflection) continue;
        // One bounce, sampled from the material at the primary hit; it is
        // the same for every light, so shared too.
        render::SurfaceInteraction faced = *first;
        render::faceForward(faced, wo);
        Rng rng(hashSeed(spec_.seed, uint64_t(camera.id) + 1, pixel), uint64_t(s) + (1ull << 32));
        render::Vec2 u2(rng.uniformFloat(), rng.uniformFloat());
        float uc = rng.uniformFloat();
        Vec3 woLocal = faced.shading.toLocal(wo);
        std::optional<render::BsdfSample> bs;
        if (primary[i] >= 0 && !points.back().other)  // the ground-truth SVBRDF, already evaluated
          bs = render::samplePlastic(points.back().lobes, woLocal, u2, uc);
        else
          bs = faced.material->sample(faced.shadingPoint(), woLocal, u2, uc);
        if (!bs || bs->pdf <= 0 || (bs->flags & render::kBsdfSpecular)) continue;
        Vec3 wi = faced.shading.fromLocal(bs->wi);
        if (faced.geometricNormal.dot(wi) <= 0) continue;
        ++rays;
        std::optional<render::SurfaceInteraction> second = scene_.intersect(scene_.spawnOrigin(faced, wi), wi);
        if (!second) continue;
        bounceWeight[i] = bs->value;
        secondary[i] = -2;  // a bounce hit, not (yet) a prepared point
        if (prepareShadePoint(scene_, *second, -wi, p)) {
          secondary[i] = int(points.size());
          points.push_back(p);
        }
      }
    }
  }
  const size_t nl = lights.size();
  std::vector<DeltaLight> deltaLights(nl);
  for (size_t l = 0; l < nl; ++l) deltaLights[l] = deltaLightOf(*lights[l]);
  // Reuse the caller's buffers: every pixel is written below.
  images.resize(nl);
  for (Image& image : images)
    if (image.width != w || image.height != h || image.pixels.size() != size_t(w) * h * 3) image = Image(w, h);

  // Pixel by pixel, all lights at once: the shadow rays of one point leave
  // from one origin one after another, as coherent as rays can be.
  const float weight = 1.f / float(spp);
  const LightLanes lanes(deltaLights);
  uint64_t shadowRays = 0;
  // The images are written a chunk of a row at a time, contiguously per
  // image and past the caches (a camera's images far exceed them): written
  // pixel by pixel, 151 images' cache lines would evict the BVH the shadow
  // rays need.
  const int chunk = 32;
  #pragma omp parallel for schedule(dynamic, 2) reduction(+ : shadowRays)
  for (int y = 0; y < h; ++y) {
    std::vector<RGB> sum(nl), direct(lanes.padded), bounced(lanes.padded);
    std::vector<float> block(nl * chunk * 3);  // [light][pixel of the chunk][channel]
    const std::vector<ShadePoint>& points = rowPoints[size_t(y)];
    for (int x0 = 0; x0 < w; x0 += chunk) {
      const int n = std::min(chunk, w - x0);
      std::fill(block.begin(), block.end(), 0.f);
      for (int k = 0; k < n; ++k) {
        size_t pixel = size_t(y) * w + size_t(x0 + k);
        bool any = false;
        for (int s = 0; s < spp && !any; ++s) any = hit[pixel * spp + size_t(s)];
        if (!any) continue;  // black in every image
        std::fill(sum.begin(), sum.end(), RGB::Zero());
        for (int s = 0; s < spp; ++s) {
          size_t i = pixel * spp + size_t(s);
          if (!hit[i]) continue;
          if (primary[i] >= 0)
            shadeAllLights(scene_, points[size_t(primary[i])], deltaLights, lanes, direct.data(), shadowRays);
          else
            std::fill(direct.begin(), direct.end(), RGB::Zero());
          if (secondary[i] == -1) {
            for (size_t l = 0; l < nl; ++l) sum[l] += direct[l];
            continue;
          }
          if (secondary[i] >= 0)
            shadeAllLights(scene_, points[size_t(secondary[i])], deltaLights, lanes, bounced.data(), shadowRays);
          else
            std::fill(bounced.begin(), bounced.end(), RGB::Zero());
          for (size_t l = 0; l < nl; ++l) sum[l] += direct[l] + bounceWeight[i] * bounced[l];
        }
        for (size_t l = 0; l < nl; ++l) {
          float* out = &block[(l * chunk + size_t(k)) * 3];
          for (int c = 0; c < 3; ++c) out[c] = sum[l][c] * weight;
        }
      }
      for (size_t l = 0; l < nl; ++l) streamFloats(images[l].at(x0, y), &block[l * chunk * 3], size_t(n) * 3);
    }
    finishStreaming();
  }
  // Camera and bounce rays, and the shadow rays actually traced.
  rays_ += rays + shadowRays;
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
  std::vector<Image> images;  // reused from camera to camera

  std::map<int, std::vector<int>> lightsOf;  // camera id -> light ids, in the order asked
  for (auto [c, l] : pairs) lightsOf[c].push_back(l);
  SynthResult result;
  for (const auto& [cameraId, lightIds] : lightsOf) {
    std::vector<const Light*> lights;
    for (int id : lightIds) lights.push_back(&truth.rig.light(id));
    renderer.renderCamera(truth.rig.camera(cameraId), lights, images);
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
          {"every", spec.every},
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
