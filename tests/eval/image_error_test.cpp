#include "dome/eval/image_error.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "dome/eval/ciede2000.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace dome::eval {
namespace {

Image constant(int w, int h, float v) { return Image(w, h, v); }

// A smooth pattern with noise: structure for SSIM to see.
Image pattern(int w, int h, uint64_t seed, float noise) {
  Image image(w, h);
  Rng rng(seed);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < 3; ++k)
        image.at(x, y)[k] = std::max(0.f, 0.3f + 0.25f * std::sin(0.3f * x + k) * std::cos(0.2f * y) +
                                              noise * (rng.uniformFloat() - 0.5f));
  return image;
}

TEST(ImageError, IdenticalImages) {
  Image a = pattern(32, 24, 1, 0.1f);
  ImageError e = computeImageError(a, a);
  EXPECT_EQ(e.pixels, 32u * 24u);
  EXPECT_EQ(e.mse, 0.0);
  EXPECT_EQ(e.relMse, 0.0);
  EXPECT_TRUE(std::isinf(e.psnrLinear));
  EXPECT_TRUE(std::isinf(e.psnrSrgb));
  EXPECT_NEAR(e.ssim, 1.0, 1e-12);
  EXPECT_EQ(e.deltaE2000Max, 0.0);
  EXPECT_TRUE(jsonFromImageError(e)["psnr_linear"].is_null());
}

TEST(ImageError, KnownNoiseGivesClosedFormMsePsnrAndRelMse) {
  // Reference 0.5 everywhere, test 0.5 +- delta in a checkerboard:
  // MSE = delta^2, PSNR = 10 log10(peak^2 / delta^2), relMSE = delta^2 / (0.25 + eps).
  const float delta = 0.05f;
  Image ref = constant(40, 30, 0.5f), test = ref;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      for (int k = 0; k < 3; ++k) test.at(x, y)[k] += ((x + y) % 2 ? delta : -delta);
  ImageErrorOptions options;
  options.peak = 2.0;
  ImageError e = computeImageError(test, ref, {}, options);
  const double d = double(0.5f + delta) - 0.5;  // the float step actually stored
  EXPECT_NEAR(e.mse, d * d, 1e-9);
  EXPECT_NEAR(e.rmse, std::abs(d), 1e-9);
  EXPECT_NEAR(e.psnrLinear, 10 * std::log10(4.0 / (d * d)), 1e-6);
  EXPECT_NEAR(e.relMse, d * d / (0.25 + 1e-2), 1e-9);
  // The sRGB curve at 0.5 +- delta: compute the encoded differences directly.
  const double up = srgbFromLinear(0.5f + delta) - srgbFromLinear(0.5f);
  const double down = srgbFromLinear(0.5f - delta) - srgbFromLinear(0.5f);
  EXPECT_NEAR(e.psnrSrgb, 10 * std::log10(1.0 / (0.5 * (up * up + down * down))), 1e-4);
}

TEST(ImageError, SsimOfConstantImagesIsTheLuminanceTerm) {
  // No variance: SSIM = (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1), C1 = 0.01^2,
  // mu the tone-mapped luminance.
  for (float a : {0.05f, 0.2f, 0.7f}) {
    for (float b : {0.1f, 0.5f}) {
      const double x = srgbFromLinear(a), y = srgbFromLinear(b), c1 = 1e-4;
      ImageError e = computeImageError(constant(16, 16, a), constant(16, 16, b));
      EXPECT_NEAR(e.ssim, (2 * x * y + c1) / (x * x + y * y + c1), 1e-6) << a << " " << b;
    }
  }
}

TEST(ImageError, SsimOfOpposedRampsIsClosedForm) {
  // x = mu + s (i - c), y = mu - s (i - c): in the window centred on column j
  // the means are mu +- d with d = s (j - c), both variances are v = s^2 sum g k^2
  // (g the window, symmetric) and the covariance is -v, so
  // SSIM = (2 (mu^2 - d^2) + C1) / (2 (mu^2 + d^2) + C1) * (C2 - 2 v) / (C2 + 2 v).
  const int w = 30, h = 20, c = 15;
  const double mu = 0.5, slope = 0.01;
  std::vector<float> x(size_t(w * h)), y(size_t(w * h));
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      x[size_t(j * w + i)] = float(mu + slope * (i - c));
      y[size_t(j * w + i)] = float(mu - slope * (i - c));
    }
  std::vector<float> map = ssimMap(x, y, w, h);
  std::vector<double> g = ssimWindow();
  double v = 0;
  for (int k = 0; k < 11; ++k) v += g[size_t(k)] * (k - 5) * (k - 5);
  v *= slope * slope;
  const double c1 = 1e-4, c2 = 9e-4, contrast = (c2 - 2 * v) / (2 * v + c2);
  double sum = 0;
  for (int j = 5; j < w - 5; ++j) {
    const double d = slope * (j - c);
    const double expected = (2 * (mu * mu - d * d) + c1) / (2 * (mu * mu + d * d) + c1) * contrast;
    EXPECT_NEAR(map[size_t(10 * w + j)], expected, 1e-5) << "column " << j;
    sum += expected;
  }
  EXPECT_TRUE(std::isnan(map[0]));
  EXPECT_TRUE(std::isnan(map[size_t(4 * w + 10)]));
  EXPECT_NEAR(meanSsim(map, {}), sum / (w - 10), 1e-5);
}

std::string pythonWithNumpy() {
  for (const char* candidate : {"/usr/bin/python3", "python3"}) {
    std::string command = std::string(candidate) + " -c 'import numpy' 2>/dev/null";
    if (std::system(command.c_str()) == 0) return candidate;
  }
  return {};
}

TEST(ImageError, SsimMatchesAnIndependentNumpyComputation) {
  const std::string python = pythonWithNumpy();
  if (python.empty()) GTEST_SKIP() << "python3 with numpy (Debian python3-numpy) is not installed";
  test::TempDir dir;
  const int w = 37, h = 29;
  Image ref = pattern(w, h, 5, 0.2f), test = pattern(w, h, 6, 0.35f);
  for (size_t i = 0; i < test.pixels.size(); i += 7) test.pixels[i] *= 3.f;  // some clamped by the tone mapping
  ImageMask mask(size_t(w * h), 0);
  for (int y = 8; y < 25; ++y)
    for (int x = 3; x < 20; ++x) mask[size_t(y * w + x)] = 1;
  const double exposure = 0.5;
  {
    std::ofstream(dir / "a.f32", std::ios::binary).write(reinterpret_cast<const char*>(test.pixels.data()), std::streamsize(test.pixels.size() * 4));
    std::ofstream(dir / "b.f32", std::ios::binary).write(reinterpret_cast<const char*>(ref.pixels.data()), std::streamsize(ref.pixels.size() * 4));
    std::ofstream(dir / "m.u8", std::ios::binary).write(reinterpret_cast<const char*>(mask.data()), std::streamsize(mask.size()));
  }
  const std::string script = std::string(DOME_SOURCE_DIR) + "/tests/eval/ssim_reference.py";
  const std::string command = python + " " + script + " " + std::to_string(w) + " " + std::to_string(h) + " " +
                              (dir / "a.f32").string() + " " + (dir / "b.f32").string() + " " +
                              (dir / "m.u8").string() + " " + std::to_string(exposure);
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  double whole = 0, masked = 0;
  ASSERT_EQ(std::fscanf(pipe, "%lf %lf", &whole, &masked), 2);
  ASSERT_EQ(pclose(pipe), 0);

  ImageErrorOptions options;
  options.exposureStops = exposure;
  ImageError e = computeImageError(test, ref, {}, options);
  ImageError inMask = computeImageError(test, ref, mask, options);
  EXPECT_NEAR(e.ssim, whole, 1e-6);
  EXPECT_NEAR(inMask.ssim, masked, 1e-6);
  EXPECT_GT(whole, 0.05);  // a non-trivial value
  EXPECT_LT(whole, 0.95);
}

TEST(ImageError, MaskRestrictsEveryMetric) {
  const int w = 24, h = 24;
  Image ref = pattern(w, h, 2, 0.1f), test = ref;
  ImageMask mask(size_t(w * h), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x < 12) mask[size_t(y * w + x)] = 1;
      else test.at(x, y)[0] += 0.3f;  // differences only outside the mask
    }
  ImageError e = computeImageError(test, ref, mask);
  EXPECT_EQ(e.pixels, size_t(12 * 24));
  EXPECT_EQ(e.mse, 0.0);
  EXPECT_EQ(e.deltaE2000Max, 0.0);
  ImageError all = computeImageError(test, ref);
  EXPECT_GT(all.mse, 0.0);
  EXPECT_LT(all.ssim, 1.0);
  EXPECT_THROW(computeImageError(test, ref, ImageMask(size_t(w * h), 0)), InputError);
}

TEST(ImageError, DeltaE2000IsOfTheToneMappedColours) {
  Image a = constant(12, 12, 0.2f), b = constant(12, 12, 0.25f);
  ImageErrorOptions options;
  options.exposureStops = 1;
  ImageError e = computeImageError(a, b, {}, options);
  const double expected = ciede2000(labFromLinearSrgb(Eigen::Vector3d::Constant(0.4)), labFromLinearSrgb(Eigen::Vector3d::Constant(0.5)));
  EXPECT_NEAR(e.deltaE2000Mean, expected, 1e-4);
  EXPECT_NEAR(e.deltaE2000Max, expected, 1e-4);
  // Exposure saturating both at white: no colour difference left.
  options.exposureStops = 4;
  EXPECT_EQ(computeImageError(a, b, {}, options).deltaE2000Max, 0.0);
}

TEST(ImageError, IsIdenticalForAnyThreadCount) {
  Image a = pattern(64, 48, 8, 0.3f), b = pattern(64, 48, 9, 0.1f);
  omp_set_num_threads(1);
  const std::string one = jsonFromImageError(computeImageError(a, b)).dump();
  omp_set_num_threads(2);
  EXPECT_EQ(jsonFromImageError(computeImageError(a, b)).dump(), one);
}

TEST(ImageError, BadInput) {
  EXPECT_THROW(computeImageError(constant(20, 20, 0), constant(20, 21, 0)), InputError);
  EXPECT_THROW(computeImageError(constant(10, 20, 0), constant(10, 20, 0)), InputError);  // smaller than the window
}

TEST(PerPixelError, KindsAgreeWithTheirDefinitions) {
  Image ref = constant(12, 12, 0.5f), test = ref;
  test.at(3, 4)[1] = 0.8f;
  std::vector<float> abs = perPixelError(test, ref, ErrorMapKind::Absolute);
  EXPECT_NEAR(abs[4 * 12 + 3], 0.3 / 3, 1e-6);
  EXPECT_EQ(abs[0], 0.f);
  std::vector<float> rel = perPixelError(test, ref, ErrorMapKind::Relative);
  EXPECT_NEAR(rel[4 * 12 + 3], 0.09 / (0.25 + 0.01) / 3, 1e-6);
  std::vector<float> de = perPixelError(test, ref, ErrorMapKind::DeltaE2000);
  EXPECT_GT(de[4 * 12 + 3], 1.0f);
  std::vector<float> ssim = perPixelError(test, ref, ErrorMapKind::Ssim);
  EXPECT_TRUE(std::isnan(ssim[0]));
  EXPECT_NEAR(ssim[5 * 12 + 5], 1.0 - double(ssimMap(toneMappedLuminance(test, 0), toneMappedLuminance(ref, 0), 12, 12)[5 * 12 + 5]), 1e-6);
}

TEST(ReadMask, NonZeroIsInsideAndSizeIsChecked) {
  test::TempDir dir;
  Image m(8, 6, 0.f);
  m.at(2, 3)[0] = 1.f;
  m.at(5, 1)[2] = 0.5f;
  writePngSrgb(dir / "mask.png", m);
  ImageMask mask = readMask(dir / "mask.png", 8, 6);
  size_t inside = 0;
  for (uint8_t v : mask) inside += v != 0;
  EXPECT_EQ(inside, 2u);
  EXPECT_TRUE(mask[3 * 8 + 2]);
  EXPECT_TRUE(mask[1 * 8 + 5]);
  EXPECT_THROW(readMask(dir / "mask.png", 8, 7), InputError);
}

}  // namespace
}  // namespace dome::eval
