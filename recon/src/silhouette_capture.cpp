// silhouettesFromCapture: every camera's light stack thresholded, with what
// only the whole capture shows: the backdrop noise of cameras that see no
// backdrop, and the holder plate's albedo.
#include "dome/datasets/error.h"
#include "dome/recon/silhouette.h"
#include "mask_ops.h"

#include <algorithm>

namespace dome::recon {
namespace {

// Light stacks stay in memory between the passes when all of them together
// take at most this; else the cameras that need a second pass read theirs
// again.
constexpr size_t kKeepStacksBytes = size_t(1) << 30;

struct CameraWork {
  std::vector<int> lights;
  std::optional<Image> dark;
  LightStack stack;  // kept from the first pass, or empty
  Mask mask, plate;
  CameraThreshold record;
  PlateRatios ratios;
  double step = 0;  // the own-flash image's quantisation step
  bool usable = false;
  std::string error;
};

std::optional<std::filesystem::path> darkFolderOf(const Capture& capture, const SilhouetteSourceOptions& options) {
  if (options.darkFolder) {
    if (options.darkFolder->empty()) return std::nullopt;
    if (!std::filesystem::is_directory(*options.darkFolder))
      throw InputError(options.darkFolder->string() + ": no such folder of dark frames");
    return *options.darkFolder;
  }
  std::filesystem::path own = capture.folder / "darks";
  if (std::filesystem::is_directory(own)) return own;
  return std::nullopt;
}

void masksFromFolder(const Capture& capture, const std::filesystem::path& folder, ProgressBar* progress,
                     std::vector<Mask>& masks, std::vector<int>& usable) {
  const auto& cameras = capture.rig.cameras;
  std::vector<std::string> errors(cameras.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < int(cameras.size()); ++i) {
    const Camera& camera = cameras[i];
    try {
      std::filesystem::path path = maskPath(folder, camera.id);
      if (!std::filesystem::exists(path))
        throw InputError(path.string() + ": mask missing for camera " + std::to_string(camera.id));
      masks[i] = readMask(path);
      if (masks[i].width != camera.width || masks[i].height != camera.height)
        throw InputError(path.string() + ": mask size differs from camera " + std::to_string(camera.id));
      usable[i] = 1;
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
    advance(progress);
  }
  for (const std::string& e : errors)
    if (!e.empty()) throw InputError(e);
}

}  // namespace

Silhouettes silhouettesFromCapture(const Capture& capture, const SilhouetteSourceOptions& options,
                                   ProgressBar* progress) {
  const auto& cameras = capture.rig.cameras;
  std::vector<Mask> masks(cameras.size());
  std::vector<int> usable(cameras.size(), 0);
  Silhouettes result;

  if (options.maskFolder) {
    masksFromFolder(capture, *options.maskFolder, progress, masks, usable);
  } else {
    const SilhouetteOptions& sil = options.silhouette;
    const std::optional<std::filesystem::path> darkFolder = darkFolderOf(capture, options);
    const Eigen::Vector3d centre = rigCentre(capture.rig);
    std::vector<CameraWork> work(cameras.size());
    size_t stackBytes = 0;
    for (size_t i = 0; i < cameras.size(); ++i) {
      work[i].lights = silhouetteLights(capture, cameras[i], centre, options.lights);
      stackBytes += (work[i].lights.size() + 1) * size_t(cameras[i].width) * cameras[i].height * sizeof(float);
    }
    const bool keepStacks = stackBytes <= kKeepStacksBytes;
    const bool holder = options.holder.mode != HolderMode::Off;
    const double height = options.holder.height;

    // First pass: each camera on its own.
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < int(cameras.size()); ++i) {
      CameraWork& w = work[i];
      const Camera& camera = cameras[i];
      try {
        if (!w.lights.empty()) {
          if (darkFolder) w.dark = loadDarkFrame(*darkFolder, camera);
          LightStack stack = loadLightStack(capture, camera, w.lights, w.dark ? &*w.dark : nullptr);
          w.record.cameraId = camera.id;
          w.record.darkFrame = w.dark.has_value();
          w.mask = thresholdStack(stack, sil, nullptr, w.record);
          w.step = stack.quantisationStep;
          if (holder) addPlateRatios(stack, plateShading(capture.rig, camera, w.lights, height), w.mask, w.ratios);
          if (keepStacks) w.stack = std::move(stack);
          w.usable = true;
        }
      } catch (const std::exception& e) {
        w.error = e.what();
      }
      advance(progress);
    }
    for (const CameraWork& w : work)
      if (!w.error.empty()) throw InputError(w.error);

    // A camera whose darkest pixels lie further above a backdrop of the
    // capture than a seed must sees none (the holder fills its frame): it
    // takes that backdrop's noise. The capture's backdrop is the camera's at
    // the first quartile of the thresholds (a dome's low cameras see over
    // the holder; the median camera may not).
    std::optional<BackdropNoise> reference;
    std::vector<int> pool(cameras.size(), 0);
    if (!sil.threshold && sil.method == ThresholdMethod::Noise) {
      std::vector<const CameraWork*> order;
      for (const CameraWork& w : work)
        if (w.usable) order.push_back(&w);
      std::sort(order.begin(), order.end(), [](const CameraWork* a, const CameraWork* b) {
        return a->record.threshold < b->record.threshold;
      });
      const CameraThreshold& q = order[order.size() / 4]->record;
      reference = BackdropNoise{q.level, q.sigma, 0};
      // Stored codes tell what black is: a backdrop more than a seed of
      // codes above it is none (the holder fills every frame), and black is
      // taken as code 0 with one code of noise.
      const double step = order[order.size() / 4]->step;
      if (step > 0 && q.level > sil.noise.seed * step) reference = BackdropNoise{0, step, 0};
      for (size_t i = 0; i < work.size(); ++i)
        pool[i] = work[i].usable && work[i].record.level > reference->level + sil.noise.seed * reference->sigma;
    }
    auto stackOf = [&](CameraWork& w, const Camera& camera) {
      return keepStacks ? std::move(w.stack) : loadLightStack(capture, camera, w.lights, w.dark ? &*w.dark : nullptr);
    };
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < int(cameras.size()); ++i) {
      CameraWork& w = work[i];
      if (!pool[i]) continue;
      try {
        LightStack stack = stackOf(w, cameras[i]);
        w.mask = thresholdStack(stack, sil, &*reference, w.record);
        if (holder) {
          w.ratios = PlateRatios();
          addPlateRatios(stack, plateShading(capture.rig, cameras[i], w.lights, height), w.mask, w.ratios);
        }
        if (keepStacks) w.stack = std::move(stack);
      } catch (const std::exception& e) {
        w.error = e.what();
      }
    }
    for (const CameraWork& w : work)
      if (!w.error.empty()) throw InputError(w.error);

    std::vector<PlateRatios> ratios;
    for (const CameraWork& w : work)
      if (w.usable) ratios.push_back(w.ratios);
    result.holder = findHolder(ratios, options.holder);
    if (!holder) result.holder.mode = HolderMode::Off;
    // The sensor's noise for the plate's tolerance: the reference backdrop's.
    const double plateNoise = reference ? 3 * reference->sigma : 0;

    // The plate's pixels in every camera; then whether it is there, and
    // left out. With 3 lights or more per camera the match is strong enough
    // to take the plate also where the object encloses it (a torus's hole).
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < int(cameras.size()); ++i) {
      CameraWork& w = work[i];
      if (!w.usable || !holder || result.holder.samples == 0) continue;
      try {
        const Camera& camera = cameras[i];
        LightStack stack = stackOf(w, camera);
        PlatePixels plate = holderPixels(stack, plateShading(capture.rig, camera, w.lights, height), w.mask,
                                         result.holder, options.holder, plateNoise);
        w.record.plateShare = plate.share;
        w.plate = stack.planes.size() >= 3 ? std::move(plate.all) : std::move(plate.reaching);
      } catch (const std::exception& e) {
        w.error = e.what();
      }
      w.stack = LightStack();
    }
    for (const CameraWork& w : work)
      if (!w.error.empty()) throw InputError(w.error);
    if (holder && result.holder.samples > 0) {
      std::vector<double> shares;
      for (const CameraWork& w : work)
        if (w.usable) shares.push_back(w.record.plateShare);
      std::nth_element(shares.begin(), shares.begin() + shares.size() / 2, shares.end());
      result.holder.share = shares[shares.size() / 2];
      result.holder.present =
          options.holder.mode == HolderMode::Plane || result.holder.share >= options.holder.minShare;
    }
    for (CameraWork& w : work) {
      if (!w.usable || !result.holder.present) continue;
      const Mask& plate = w.plate;
      for (size_t p = 0; p < plate.pixels.size(); ++p) w.mask.pixels[p] &= !plate.pixels[p];
      // What the plate leaves of its far edge, mixed with the backdrop:
      // lines one or two pixels thin, beside it or on their own.
      Mask opened = maskops::morph(maskops::morph(w.mask, 1, false), 1, true);
      Mask besidePlate = maskops::morph(plate, 1, true);
      for (size_t p = 0; p < plate.pixels.size(); ++p) w.mask.pixels[p] &= opened.pixels[p] || !besidePlate.pixels[p];
      maskops::dropThinComponents(w.mask);
      w.record.holderPixels = plate.insideCount();
    }

    for (size_t i = 0; i < cameras.size(); ++i) {
      if (!work[i].usable) continue;
      cleanMask(work[i].mask, sil);
      masks[i] = std::move(work[i].mask);
      usable[i] = 1;
      result.thresholds.push_back(work[i].record);
    }
  }

  // A camera without an image under its own flash has no silhouette: it is
  // left out, and said so (a dome whose camera failed must hear which).
  std::vector<std::string> withoutFlashImage;
  for (size_t i = 0; i < cameras.size(); ++i)
    if (!usable[i])
      withoutFlashImage.push_back("camera " + std::to_string(cameras[i].id) + ": " +
                                  (cameras[i].flash ? "no image under its own flash (light " +
                                                          std::to_string(*cameras[i].flash) + ")"
                                                    : std::string("no flash of its own in rig.json")));
  std::vector<std::string> degenerate;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (!usable[i]) continue;
    MaskProblem problem = diagnoseMask(masks[i]);
    if (problem != MaskProblem::None) {
      degenerate.push_back("camera " + std::to_string(cameras[i].id) + ": " + describeMaskProblem(problem));
      continue;
    }
    result.cameras.push_back(cameras[i]);
    result.masks.push_back(std::move(masks[i]));
  }
  if (!degenerate.empty() && !options.skipDegenerate) {
    std::string message = "degenerate silhouettes (use --skip-degenerate to leave these cameras out): ";
    for (size_t i = 0; i < degenerate.size(); ++i) message += (i ? "; " : "") + degenerate[i];
    throw InputError(message);
  }
  result.skipped = withoutFlashImage;
  result.skipped.insert(result.skipped.end(), degenerate.begin(), degenerate.end());
  if (result.cameras.empty())
    throw InputError(capture.folder.string() + ": no camera has an image under its own flash (or a usable mask)");
  return result;
}

}  // namespace dome::recon
