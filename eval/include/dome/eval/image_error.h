// Appearance error of an image against a reference image, over the whole
// image or a mask. Definitions (eval/README.md has them in full):
//   tone mapping   T(v) = srgb(clamp(v * 2^exposure, 0, 1)), per channel (what writePngSrgb stores)
//   mse, rmse      over every channel of every pixel in the mask, linear values
//   relMse         mean((a - b)^2 / (b^2 + eps)), b the reference, eps = 1e-2 by default
//   psnrLinear     10 log10(peak^2 / mse), peak stated (default 1)
//   psnrSrgb       the same on T(a), T(b) with peak 1 (255 in 8-bit terms)
//   ssim           Wang et al. 2004: Gaussian window 11 x 11, sigma 1.5,
//                  K1 = 0.01, K2 = 0.03, data range 1, on T(Y) where Y is the
//                  Rec. 709 luminance of the linear pixel; the mean of the
//                  SSIM map over window centres in the mask whose window fits
//                  in the image (no padding, no downsampling)
//   deltaE2000     CIEDE2000 between the CIELAB (D65) of T(a) and T(b)
#pragma once
#include "dome/datasets/image.h"

#include <nlohmann/json_fwd.hpp>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace dome::eval {

// One byte per pixel (row-major), non-zero inside; empty means every pixel.
using ImageMask = std::vector<uint8_t>;

// A mask from any image file OpenImageIO reads: inside where any channel is
// non-zero. InputError names the file when it is unreadable or not width x height.
ImageMask readMask(const std::filesystem::path& path, int width, int height);

struct ImageErrorOptions {
  double peak = 1.0;            // linear PSNR peak
  double exposureStops = 0.0;   // exposure of the tone mapping
  double relMseEpsilon = 1e-2;  // eps of relMSE
};

struct ImageError {
  size_t pixels = 0;  // pixels compared (in the mask)
  double mse = 0, rmse = 0, relMse = 0;
  double psnrLinear = 0, psnrSrgb = 0;  // +infinity for identical images
  double ssim = 0;
  double deltaE2000Mean = 0, deltaE2000P95 = 0, deltaE2000Max = 0;
  ImageErrorOptions options;
};

// The tone mapping T of one linear value.
float toneMapSrgb(float linear, double exposureStops);
// T of the Rec. 709 luminance of each pixel: the plane SSIM is computed on.
std::vector<float> toneMappedLuminance(const Image& image, double exposureStops);

// Gaussian weights of the SSIM window (11 taps, sigma 1.5, summing to 1).
std::vector<double> ssimWindow();
// SSIM map of two planes; NaN at pixels whose window does not fit.
std::vector<float> ssimMap(const std::vector<float>& x, const std::vector<float>& y, int width, int height,
                           double dataRange = 1.0);
// Mean SSIM over the defined map values inside the mask.
double meanSsim(const std::vector<float>& map, const ImageMask& mask);

enum class ErrorMapKind {
  Absolute,    // mean over channels of |a - b|, linear
  Relative,    // mean over channels of (a - b)^2 / (b^2 + eps)
  DeltaE2000,  // CIEDE2000 of the tone-mapped colours
  Ssim,        // 1 - SSIM (NaN near the border)
};
std::vector<float> perPixelError(const Image& test, const Image& reference, ErrorMapKind kind,
                                 const ImageErrorOptions& options = {});

// InputError when the sizes differ, an image is smaller than the SSIM window,
// or the mask is empty.
ImageError computeImageError(const Image& test, const Image& reference, const ImageMask& mask = {},
                             const ImageErrorOptions& options = {});

nlohmann::json jsonFromImageError(const ImageError& error);

}  // namespace dome::eval
