#include "dome/eval/image_error.h"

#include "dome/datasets/error.h"
#include "dome/eval/ciede2000.h"
#include "dome/eval/geometric_error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dome::eval {
namespace {

constexpr int kRadius = 5;  // 11-tap window

std::string sizeString(const Image& image) {
  return std::to_string(image.width) + "x" + std::to_string(image.height);
}

void checkSizes(const Image& test, const Image& reference) {
  if (test.width != reference.width || test.height != reference.height)
    throw InputError("image sizes differ: " + sizeString(test) + " against reference " + sizeString(reference));
  if (test.empty()) throw InputError("empty image");
}

double luminance(const float* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

Lab toneMappedLab(const float* rgb, double exposureStops) {
  Eigen::Vector3d linear;
  // T then back to linear for CIELAB: the clamp of T is what matters.
  for (int k = 0; k < 3; ++k) linear[k] = linearFromSrgb(toneMapSrgb(rgb[k], exposureStops));
  return labFromLinearSrgb(linear);
}

double psnr(double peak, double mse) {
  return mse > 0 ? 10 * std::log10(peak * peak / mse) : std::numeric_limits<double>::infinity();
}

}  // namespace

ImageMask readMask(const std::filesystem::path& path, int width, int height) {
  Image image = readImage(path, ImageTransfer::Linear);
  if (image.width != width || image.height != height)
    throw InputError(path.string() + ": mask is " + sizeString(image) + ", the images are " + std::to_string(width) +
                     "x" + std::to_string(height));
  ImageMask mask(size_t(width) * size_t(height));
  for (size_t i = 0; i < mask.size(); ++i) {
    const float* p = &image.pixels[3 * i];
    mask[i] = p[0] != 0 || p[1] != 0 || p[2] != 0;
  }
  return mask;
}

float toneMapSrgb(float linear, double exposureStops) {
  const float gain = float(std::exp2(exposureStops));
  return srgbFromLinear(std::clamp(linear * gain, 0.f, 1.f));
}

std::vector<float> toneMappedLuminance(const Image& image, double exposureStops) {
  std::vector<float> plane(size_t(image.width) * size_t(image.height));
  for (size_t i = 0; i < plane.size(); ++i)
    plane[i] = toneMapSrgb(float(luminance(&image.pixels[3 * i])), exposureStops);
  return plane;
}

std::vector<double> ssimWindow() {
  std::vector<double> w(2 * kRadius + 1);
  double sum = 0;
  for (int i = -kRadius; i <= kRadius; ++i) sum += w[size_t(i + kRadius)] = std::exp(-0.5 * i * i / (1.5 * 1.5));
  for (double& v : w) v /= sum;
  return w;
}

std::vector<float> ssimMap(const std::vector<float>& x, const std::vector<float>& y, int width, int height,
                           double dataRange) {
  const std::vector<double> w = ssimWindow();
  const double c1 = std::pow(0.01 * dataRange, 2), c2 = std::pow(0.03 * dataRange, 2);
  std::vector<float> map(size_t(width) * size_t(height), std::numeric_limits<float>::quiet_NaN());
  if (width < 2 * kRadius + 1 || height < 2 * kRadius + 1) return map;
  // Separable Gaussian: horizontal sums of x, y, x^2, y^2, xy for every row, then vertical.
  const int innerW = width - 2 * kRadius;
  std::vector<double> rows(size_t(5) * size_t(innerW) * size_t(height));
  auto rowAt = [&](int q, int cx, int py) -> double& { return rows[(size_t(q) * size_t(height) + size_t(py)) * size_t(innerW) + size_t(cx)]; };
#pragma omp parallel for schedule(static)
  for (int py = 0; py < height; ++py) {
    for (int cx = 0; cx < innerW; ++cx) {
      double s[5] = {0, 0, 0, 0, 0};
      for (int k = 0; k <= 2 * kRadius; ++k) {
        const size_t i = size_t(py) * size_t(width) + size_t(cx + k);
        const double a = x[i], b = y[i];
        s[0] += w[size_t(k)] * a, s[1] += w[size_t(k)] * b;
        s[2] += w[size_t(k)] * a * a, s[3] += w[size_t(k)] * b * b, s[4] += w[size_t(k)] * a * b;
      }
      for (int q = 0; q < 5; ++q) rowAt(q, cx, py) = s[q];
    }
  }
#pragma omp parallel for schedule(static)
  for (int cy = kRadius; cy < height - kRadius; ++cy) {
    for (int cx = 0; cx < innerW; ++cx) {
      double s[5] = {0, 0, 0, 0, 0};
      for (int k = 0; k <= 2 * kRadius; ++k)
        for (int q = 0; q < 5; ++q) s[q] += w[size_t(k)] * rowAt(q, cx, cy - kRadius + k);
      const double mx = s[0], my = s[1];
      const double vx = s[2] - mx * mx, vy = s[3] - my * my, cxy = s[4] - mx * my;
      const double ssim = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      map[size_t(cy) * size_t(width) + size_t(cx + kRadius)] = float(ssim);
    }
  }
  return map;
}

double meanSsim(const std::vector<float>& map, const ImageMask& mask) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    if (std::isnan(map[i]) || (!mask.empty() && !mask[i])) continue;
    sum += map[i];
    ++n;
  }
  return n > 0 ? sum / double(n) : std::nan("");
}

std::vector<float> perPixelError(const Image& test, const Image& reference, ErrorMapKind kind,
                                 const ImageErrorOptions& options) {
  checkSizes(test, reference);
  const size_t n = size_t(test.width) * size_t(test.height);
  if (kind == ErrorMapKind::Ssim) {
    std::vector<float> map = ssimMap(toneMappedLuminance(test, options.exposureStops),
                                     toneMappedLuminance(reference, options.exposureStops), test.width, test.height);
    for (float& v : map) v = 1.f - v;
    return map;
  }
  std::vector<float> values(n);
#pragma omp parallel for schedule(static)
  for (long long i = 0; i < (long long)n; ++i) {
    const float* a = &test.pixels[3 * size_t(i)];
    const float* b = &reference.pixels[3 * size_t(i)];
    double v = 0;
    if (kind == ErrorMapKind::DeltaE2000) {
      v = ciede2000(toneMappedLab(a, options.exposureStops), toneMappedLab(b, options.exposureStops));
    } else {
      for (int k = 0; k < 3; ++k) {
        const double d = double(a[k]) - double(b[k]);
        v += kind == ErrorMapKind::Absolute ? std::abs(d) : d * d / (double(b[k]) * b[k] + options.relMseEpsilon);
      }
      v /= 3;
    }
    values[size_t(i)] = float(v);
  }
  return values;
}

ImageError computeImageError(const Image& test, const Image& reference, const ImageMask& mask,
                             const ImageErrorOptions& options) {
  checkSizes(test, reference);
  const size_t n = size_t(test.width) * size_t(test.height);
  if (!mask.empty() && mask.size() != n) throw InputError("mask size differs from the images");
  if (test.width < 2 * kRadius + 1 || test.height < 2 * kRadius + 1)
    throw InputError("images of " + sizeString(test) + " are smaller than the 11x11 SSIM window");

  ImageError error;
  error.options = options;
  // CIEDE2000 per pixel in parallel; the sums run in pixel order, so they do not depend on threads.
  std::vector<double> pixelDeltaE(n, 0.0);
#pragma omp parallel for schedule(static)
  for (long long i = 0; i < (long long)n; ++i) {
    if (!mask.empty() && !mask[size_t(i)]) continue;
    pixelDeltaE[size_t(i)] = ciede2000(toneMappedLab(&test.pixels[3 * size_t(i)], options.exposureStops),
                                       toneMappedLab(&reference.pixels[3 * size_t(i)], options.exposureStops));
  }
  double squared = 0, relative = 0, squaredSrgb = 0;
  std::vector<double> deltaE;
  for (size_t i = 0; i < n; ++i) {
    if (!mask.empty() && !mask[i]) continue;
    const float* a = &test.pixels[3 * i];
    const float* b = &reference.pixels[3 * i];
    for (int k = 0; k < 3; ++k) {
      const double d = double(a[k]) - double(b[k]);
      squared += d * d;
      relative += d * d / (double(b[k]) * b[k] + options.relMseEpsilon);
      const double ds = double(toneMapSrgb(a[k], options.exposureStops)) - toneMapSrgb(b[k], options.exposureStops);
      squaredSrgb += ds * ds;
    }
    deltaE.push_back(pixelDeltaE[i]);
  }
  if (deltaE.empty()) throw InputError("the mask selects no pixel");
  error.pixels = deltaE.size();
  const double values = 3.0 * double(error.pixels);
  error.mse = squared / values;
  error.rmse = std::sqrt(error.mse);
  error.relMse = relative / values;
  error.psnrLinear = psnr(options.peak, error.mse);
  error.psnrSrgb = psnr(1.0, squaredSrgb / values);

  const std::vector<float> map = ssimMap(toneMappedLuminance(test, options.exposureStops),
                                         toneMappedLuminance(reference, options.exposureStops), test.width,
                                         test.height);
  error.ssim = meanSsim(map, mask);

  DistanceStats stats = distanceStats(std::move(deltaE));
  error.deltaE2000Mean = stats.mean;
  error.deltaE2000P95 = stats.p95;
  error.deltaE2000Max = stats.max;
  return error;
}

nlohmann::json jsonFromImageError(const ImageError& e) {
  // JSON has no infinity: identical images give null PSNRs.
  auto finite = [](double v) -> nlohmann::json { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"pixels", e.pixels},
          {"mse", e.mse},
          {"rmse", e.rmse},
          {"rel_mse", e.relMse},
          {"rel_mse_epsilon", e.options.relMseEpsilon},
          {"psnr_linear", finite(e.psnrLinear)},
          {"peak", e.options.peak},
          {"psnr_srgb", finite(e.psnrSrgb)},
          {"exposure_stops", e.options.exposureStops},
          {"ssim", finite(e.ssim)},
          {"delta_e2000_mean", e.deltaE2000Mean},
          {"delta_e2000_p95", e.deltaE2000P95},
          {"delta_e2000_max", e.deltaE2000Max}};
}

}  // namespace dome::eval
