#include "dome/recon/silhouette.h"

#include "dome/datasets/error.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace dome::recon {

size_t Mask::insideCount() const {
  size_t n = 0;
  for (uint8_t p : pixels) n += p != 0;
  return n;
}

double otsuLogLuminanceThreshold(const Image& image) {
  size_t n = size_t(image.width) * image.height;
  if (n == 0) throw InputError("empty image");
  double maxY = 0;
  for (size_t i = 0; i < n; ++i) maxY = std::max(maxY, luminance(&image.pixels[i * 3]));
  if (!(maxY > 0)) return std::numeric_limits<double>::infinity();  // all black: nothing is inside
  // Dark pixels are clamped to 1e-6 of the maximum, so exact black does not
  // stretch the histogram to -inf and still forms the "outside" class.
  const double floorY = maxY * 1e-6;
  const double lo = std::log(floorY), hi = std::log(maxY);
  constexpr int kBins = 256;
  std::array<double, kBins> histogram{};
  for (size_t i = 0; i < n; ++i) {
    double l = std::log(std::max(luminance(&image.pixels[i * 3]), floorY));
    int bin = std::clamp(int((l - lo) / (hi - lo) * kBins), 0, kBins - 1);
    histogram[bin] += 1;
  }
  double total = double(n), sumAll = 0;
  for (int b = 0; b < kBins; ++b) sumAll += b * histogram[b];
  double weightBelow = 0, sumBelow = 0, best = -1;
  int bestBin = 0;
  for (int b = 0; b < kBins - 1; ++b) {
    weightBelow += histogram[b];
    sumBelow += b * histogram[b];
    double weightAbove = total - weightBelow;
    if (weightBelow == 0 || weightAbove == 0) continue;
    double meanBelow = sumBelow / weightBelow, meanAbove = (sumAll - sumBelow) / weightAbove;
    double between = weightBelow * weightAbove * (meanBelow - meanAbove) * (meanBelow - meanAbove);
    if (between > best) best = between, bestBin = b;
  }
  if (best < 0) return maxY;  // a single grey level: no split, call it all outside
  // Threshold at the upper edge of the last "outside" bin.
  return std::exp(lo + (hi - lo) * (bestBin + 1) / kBins);
}

Mask thresholdLuminance(const Image& image, double threshold) {
  Mask mask(image.width, image.height);
  for (size_t i = 0; i < mask.pixels.size(); ++i) mask.pixels[i] = luminance(&image.pixels[i * 3]) > threshold;
  return mask;
}

namespace {

// Separable square min (erode) or max (dilate) of radius r; outside the frame
// counts as outside (0), so erosion eats objects cut by the border.
Mask morph(const Mask& in, int r, bool dilate) {
  Mask tmp(in.width, in.height), out(in.width, in.height);
  auto pass = [&](const Mask& src, Mask& dst, bool horizontal) {
    for (int y = 0; y < src.height; ++y)
      for (int x = 0; x < src.width; ++x) {
        uint8_t v = dilate ? 0 : 1;
        for (int d = -r; d <= r; ++d) {
          int xx = horizontal ? x + d : x, yy = horizontal ? y : y + d;
          uint8_t s = (xx < 0 || yy < 0 || xx >= src.width || yy >= src.height) ? 0 : src.at(xx, yy);
          v = dilate ? std::max(v, s) : std::min(v, s);
        }
        dst.at(x, y) = v;
      }
  };
  pass(in, tmp, true);
  pass(tmp, out, false);
  return out;
}

// Label connected components of pixels equal to `value` (8-connected for
// inside, 4-connected for outside, the usual pair that keeps digital topology
// consistent) and clear (set to !value) those that `remove` selects.
template <typename Remove>
void removeComponents(Mask& mask, uint8_t value, Remove remove) {
  std::vector<int> label(mask.pixels.size(), -1);
  std::vector<int> stack, members;
  const bool eight = value == 1;
  for (int y0 = 0; y0 < mask.height; ++y0)
    for (int x0 = 0; x0 < mask.width; ++x0) {
      size_t start = size_t(y0) * mask.width + x0;
      if (mask.pixels[start] != value || label[start] >= 0) continue;
      members.clear();
      stack.assign(1, int(start));
      label[start] = 1;
      bool touchesBorder = false;
      while (!stack.empty()) {
        int p = stack.back();
        stack.pop_back();
        members.push_back(p);
        int x = p % mask.width, y = p / mask.width;
        if (x == 0 || y == 0 || x == mask.width - 1 || y == mask.height - 1) touchesBorder = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0)) continue;
            int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= mask.width || yy >= mask.height) continue;
            size_t q = size_t(yy) * mask.width + xx;
            if (mask.pixels[q] == value && label[q] < 0) label[q] = 1, stack.push_back(int(q));
          }
      }
      if (remove(members.size(), touchesBorder))
        for (int p : members) mask.pixels[p] = uint8_t(!value);
    }
}

}  // namespace

void cleanMask(Mask& mask, const SilhouetteOptions& options) {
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
    removeComponents(mask, 1, [&](size_t area, bool) { return area < size_t(options.minComponentArea); });
  if (options.maxHoleArea > 0)
    removeComponents(mask, 0, [&](size_t area, bool border) { return !border && area < size_t(options.maxHoleArea); });
}

Mask silhouetteFromImage(const Image& image, const SilhouetteOptions& options) {
  double threshold = options.threshold ? *options.threshold : otsuLogLuminanceThreshold(image);
  Mask mask = thresholdLuminance(image, threshold);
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

Silhouettes silhouettesFromCapture(const Capture& capture, const SilhouetteSourceOptions& options,
                                   ProgressBar* progress) {
  const auto& cameras = capture.rig.cameras;
  std::vector<Mask> masks(cameras.size());
  std::vector<int> usable(cameras.size(), 0);
  std::vector<std::string> errors(cameras.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < int(cameras.size()); ++i) {
    const Camera& camera = cameras[i];
    try {
      if (options.maskFolder) {
        std::filesystem::path path = maskPath(*options.maskFolder, camera.id);
        if (!std::filesystem::exists(path)) throw InputError(path.string() + ": mask missing for camera " + std::to_string(camera.id));
        masks[i] = readMask(path);
        if (masks[i].width != camera.width || masks[i].height != camera.height)
          throw InputError(path.string() + ": mask size differs from camera " + std::to_string(camera.id));
        usable[i] = 1;
      } else if (camera.flash && capture.hasImage(camera.id, *camera.flash)) {
        masks[i] = silhouetteFromImage(capture.loadImage(camera.id, *camera.flash), options.silhouette);
        usable[i] = 1;
      }
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
    advance(progress);
  }
  for (const std::string& e : errors)
    if (!e.empty()) throw InputError(e);

  Silhouettes result;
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
  result.skipped = degenerate;
  if (result.cameras.empty())
    throw InputError(capture.folder.string() + ": no camera has an image under its own flash (or a usable mask)");
  return result;
}

}  // namespace dome::recon
