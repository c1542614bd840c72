#include "dome/recon/silhouette.h"

#include "dome/datasets/error.h"
#include "mask_ops.h"

#include <algorithm>
#include <cstdio>

namespace dome::recon {

size_t Mask::insideCount() const {
  size_t n = 0;
  for (uint8_t p : pixels) n += p != 0;
  return n;
}

void cleanMask(Mask& mask, const SilhouetteOptions& options) {
  using maskops::morph;
  if (options.openRadius > 0) mask = morph(morph(mask, options.openRadius, false), options.openRadius, true);
  if (options.closeRadius > 0) {
    // Closing with an outside frame would shrink objects cut by the border;
    // pad the frame by replicating so the closing only fills cracks.
    int r = options.closeRadius;
    Mask padded(mask.width + 2 * r, mask.height + 2 * r);
    for (int y = 0; y < padded.height; ++y)
      for (int x = 0; x < padded.width; ++x)
        padded.at(x, y) = mask.at(std::clamp(x - r, 0, mask.width - 1), std::clamp(y - r, 0, mask.height - 1));
    padded = morph(morph(padded, r, true), r, false);
    for (int y = 0; y < mask.height; ++y)
      for (int x = 0; x < mask.width; ++x) mask.at(x, y) = padded.at(x + r, y + r);
  }
  if (options.minComponentArea > 1)
    maskops::removeComponents(mask, 1, [&](size_t area, bool, const std::vector<int>&) {
      return area < size_t(options.minComponentArea);
    });
  if (options.maxHoleArea > 0)
    maskops::removeComponents(mask, 0, [&](size_t area, bool border, const std::vector<int>&) {
      return !border && area < size_t(options.maxHoleArea);
    });
}

ThresholdMethod parseThresholdMethod(const std::string& name) {
  if (name == "noise") return ThresholdMethod::Noise;
  if (name == "otsu-log") return ThresholdMethod::OtsuLog;
  throw InputError("--threshold-method: expected noise or otsu-log, got '" + name + "'");
}

const char* thresholdMethodName(ThresholdMethod method) {
  return method == ThresholdMethod::Noise ? "noise" : "otsu-log";
}

namespace {

Mask thresholdBrightest(const Plane& plane, double step, int lights, const SilhouetteOptions& options,
                        const BackdropNoise* pooled, CameraThreshold& record) {
  record.lights = lights;
  if (options.threshold) {
    record.method = "fixed";
    record.threshold = *options.threshold;
    return thresholdPlane(plane, *options.threshold);
  }
  if (options.method == ThresholdMethod::OtsuLog) {
    record.method = "otsu-log";
    record.threshold = otsuLogThreshold(plane);
    return thresholdPlane(plane, record.threshold);
  }
  record.method = "noise";
  BackdropNoise noise = pooled ? *pooled : estimateBackdropNoise(plane, step);
  record.pooledNoise = pooled != nullptr;
  record.level = noise.level;
  record.sigma = noise.sigma;
  record.threshold = noise.level + options.noise.grow * noise.sigma;
  return noiseThreshold(plane, noise, options.noise);
}

}  // namespace

Mask thresholdStack(const LightStack& stack, const SilhouetteOptions& options, const BackdropNoise* pooled,
                    CameraThreshold& record) {
  return thresholdBrightest(stack.brightest, stack.quantisationStep, int(stack.planes.size()), options, pooled, record);
}

Mask silhouetteFromImage(const Image& image, const SilhouetteOptions& options, CameraThreshold* record) {
  CameraThreshold local;
  Mask mask = thresholdBrightest(luminancePlane(image), quantisationStep(image), 1, options, nullptr,
                                 record ? *record : local);
  cleanMask(mask, options);
  return mask;
}

MaskProblem diagnoseMask(const Mask& mask) {
  size_t inside = mask.insideCount();
  if (inside == 0) return MaskProblem::Empty;
  if (inside == mask.pixels.size()) return MaskProblem::Full;
  bool top = false, bottom = false, left = false, right = false;
  for (int x = 0; x < mask.width; ++x) top |= mask.at(x, 0) != 0, bottom |= mask.at(x, mask.height - 1) != 0;
  for (int y = 0; y < mask.height; ++y) left |= mask.at(0, y) != 0, right |= mask.at(mask.width - 1, y) != 0;
  if (top && bottom && left && right) return MaskProblem::TouchesAllBorders;
  return MaskProblem::None;
}

const char* describeMaskProblem(MaskProblem problem) {
  switch (problem) {
    case MaskProblem::None: return "ok";
    case MaskProblem::Empty: return "empty mask (would carve everything away)";
    case MaskProblem::Full: return "full mask (carves nothing)";
    case MaskProblem::TouchesAllBorders: return "mask touches the frame on all four sides (object does not fit the view)";
  }
  return "?";
}

std::filesystem::path maskPath(const std::filesystem::path& folder, int cameraId) {
  char name[32];
  std::snprintf(name, sizeof name, "c%03d.png", cameraId);
  return folder / name;
}

void writeMaskPng(const std::filesystem::path& path, const Mask& mask) {
  // writeImage with 8-bit sRGB maps linear 1 to 255 and 0 to 0 exactly.
  Image image(mask.width, mask.height);
  for (size_t i = 0; i < mask.pixels.size(); ++i)
    image.pixels[i * 3] = image.pixels[i * 3 + 1] = image.pixels[i * 3 + 2] = mask.pixels[i] ? 1.f : 0.f;
  writeImage(path, image, ImageTransfer::Srgb, 8);
}

Mask readMask(const std::filesystem::path& path) {
  Image image = readImage(path, ImageTransfer::Linear);
  float maxValue = 0;
  for (float v : image.pixels) maxValue = std::max(maxValue, v);
  Mask mask(image.width, image.height);
  for (size_t i = 0; i < mask.pixels.size(); ++i) mask.pixels[i] = maxValue > 0 && image.pixels[i * 3] > 0.5f * maxValue;
  return mask;
}

}  // namespace dome::recon
