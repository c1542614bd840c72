// Thresholds against independent truth: images of an analytic shape made
// here (4 x 4 supersampled coverage, a falloff across the object, a dark
// region, vignetting) under Gaussian, Poisson and 8-bit dithered noise; the
// true mask is the set of pixel centres inside the shape.
#include "dome/datasets/random.h"
#include "dome/recon/silhouette.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace dome::recon {
namespace {

constexpr int kW = 200, kH = 150;

// Two overlapping discs: a concave outline.
bool inShape(double x, double y) {
  return std::hypot(x - 85, y - 78) < 45 || std::hypot(x - 138, y - 58) < 24;
}

// Object radiance at a point: a peak of 0.1 falling to 15% across the object
// (a flash's falloff), a dark band of a fifth the albedo, vignetting as
// cos^4 of a lens of focal length 150 px.
double radiance(double x, double y) {
  double falloff = std::clamp(1 - 0.85 * (x - 40) / 122, 0.15, 1.0);
  double albedo = (x > 95 && x < 112) ? 0.2 : 1.0;
  double r2 = ((x - 99.5) * (x - 99.5) + (y - 74.5) * (y - 74.5)) / (150.0 * 150.0);
  double vignette = 1 / ((1 + r2) * (1 + r2));
  return 0.1 * falloff * albedo * vignette;
}

Mask trueMask() {
  Mask m(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) m.at(x, y) = inShape(x, y);
  return m;
}

// Noise-free image: each pixel the mean over 4 x 4 points of its area.
Image cleanImage(double scale = 1) {
  Image image(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double sum = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          double px = x - 0.5 + (sx + 0.5) / 4, py = y - 0.5 + (sy + 0.5) / 4;
          if (inShape(px, py)) sum += radiance(px, py);
        }
      float* p = image.at(x, y);
      p[0] = p[1] = p[2] = float(scale * sum / 16);
    }
  return image;
}

double gaussian(Rng& rng) {
  double u = std::max(rng.uniformDouble(), 1e-300), v = rng.uniformDouble();
  return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * v);
}

Image withGaussian(Image image, double sigma, uint64_t seed) {
  Rng rng(seed);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      float n = float(sigma * gaussian(rng));
      for (int c = 0; c < 3; ++c) image.at(x, y)[c] += n;
    }
  return image;
}

// Photon noise (photons per unit radiance) plus Gaussian read noise.
Image withPoisson(Image image, double photonsPerUnit, double readSigma, uint64_t seed) {
  std::mt19937_64 engine(seed);
  Rng rng(seed + 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double mean = image.at(x, y)[0] * photonsPerUnit;
      double photons = mean > 0 ? double(std::poisson_distribution<long>(mean)(engine)) : 0.0;
      float v = float(photons / photonsPerUnit + readSigma * gaussian(rng));
      for (int c = 0; c < 3; ++c) image.at(x, y)[c] = v;
    }
  return image;
}

// 8-bit sRGB with dither, as Blender writes PNG: code = round(255 srgb(L) +
// n), n uniform in [-1, 1.5): a black backdrop comes out as codes 0 and 1.
Image as8BitSrgb(Image image, uint64_t seed) {
  Rng rng(seed);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double n = -1 + 2.5 * rng.uniformDouble();
      double code = std::clamp(std::round(255 * srgbFromLinear(std::max(0.f, image.at(x, y)[0])) + n), 0.0, 255.0);
      float v = linearFromSrgb(float(code / 255));
      for (int c = 0; c < 3; ++c) image.at(x, y)[c] = v;
    }
  return image;
}

struct MaskError {
  double iou = 0;
  size_t missing = 0, extra = 0;
  int worstDistance = 0;  // chessboard px from a wrong pixel to the nearest pixel of the other true class
};

MaskError compare(const Mask& test, const Mask& truth) {
  MaskError e;
  size_t inter = 0, uni = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      bool t = truth.at(x, y), m = test.at(x, y);
      inter += t && m, uni += t || m;
      if (t == m) continue;
      (t ? e.missing : e.extra) += 1;
      int d = 1;
      for (bool found = false; !found && d < 50; ++d)
        for (int yy = y - d; yy <= y + d && !found; ++yy)
          for (int xx = x - d; xx <= x + d && !found; ++xx)
            found = xx >= 0 && yy >= 0 && xx < kW && yy < kH && bool(truth.at(xx, yy)) != t;
      e.worstDistance = std::max(e.worstDistance, d - 1);
    }
  e.iou = uni ? double(inter) / uni : 1;
  return e;
}

// The stated accuracy on these images (about 7,800 true pixels, 400 on
// the boundary): the defaults keep every true pixel (at most 0.1% missing)
// and add only rim pixels the 4 x 4 coverage partly reaches, all on the
// true boundary (within 1 px), so IoU > 0.97; with the edge step at one
// half the mask is the true one within 1 px and IoU > 0.99.
void expectAccurate(const Mask& mask, const char* name, bool tight = false) {
  Mask truth = trueMask();
  MaskError e = compare(mask, truth);
  std::printf("%s: IoU %.4f, %zu missing, %zu extra, worst %d px\n", name, e.iou, e.missing, e.extra, e.worstDistance);
  EXPECT_GT(e.iou, tight ? 0.99 : 0.97) << name;
  EXPECT_LE(e.worstDistance, 1) << name;
  if (!tight) {
    EXPECT_LE(double(e.missing), 0.001 * double(truth.insideCount())) << name;
  }
}

SilhouetteOptions tightEdges() {
  SilhouetteOptions options;
  options.noise.edgeFraction = 0.5;
  return options;
}

TEST(SilhouetteThreshold, QuantisationStepOfAnEightBitImage) {
  Image image = as8BitSrgb(cleanImage(), 3);
  EXPECT_NEAR(quantisationStep(image), 1.0 / 255 / 12.92, 1e-9);
  // Float noise: no quantiser to speak of.
  EXPECT_LT(quantisationStep(withGaussian(cleanImage(), 5e-4, 4)), 1e-6);
}

TEST(SilhouetteThreshold, BackdropNoiseIsMeasuredOnTheImage) {
  // Backdrop level 0.01, sigma 0.002, under an object that covers a quarter.
  Image image = withGaussian(cleanImage(), 0.002, 5);
  for (float& v : image.pixels) v += 0.01f;
  BackdropNoise noise = estimateBackdropNoise(luminancePlane(image), quantisationStep(image));
  EXPECT_NEAR(noise.level, 0.01, 0.0002);
  EXPECT_NEAR(noise.sigma, 0.002, 0.0002);
  EXPECT_GT(noise.pixels, size_t(0.6 * kW * kH));
  // 8-bit codes 0 and 1: one code of noise.
  BackdropNoise quantised = estimateBackdropNoise(luminancePlane(as8BitSrgb(cleanImage(), 6)), 1.0 / 255 / 12.92);
  EXPECT_EQ(quantised.level, 0.0);
  EXPECT_NEAR(quantised.sigma, 1.0 / 255 / 12.92, 1e-9);
}

TEST(SilhouetteThreshold, NoiseMethodMatchesTheTrueMaskUnderGaussianNoise) {
  Image image = withGaussian(cleanImage(), 5e-4, 7);
  expectAccurate(silhouetteFromImage(image, {}), "gaussian");
  expectAccurate(silhouetteFromImage(image, tightEdges()), "gaussian, edge step 0.5", true);
}

TEST(SilhouetteThreshold, NoiseMethodMatchesTheTrueMaskUnderPoissonNoise) {
  Image image = withPoisson(cleanImage(), 2e4, 2e-4, 8);
  expectAccurate(silhouetteFromImage(image, {}), "poisson");
  expectAccurate(silhouetteFromImage(image, tightEdges()), "poisson, edge step 0.5", true);
}

TEST(SilhouetteThreshold, NoiseMethodMatchesTheTrueMaskInEightBitSrgb) {
  SilhouetteOptions options;
  CameraThreshold record;
  Image image = as8BitSrgb(cleanImage(), 9);
  Mask mask = silhouetteFromImage(image, options, &record);
  expectAccurate(mask, "8-bit sRGB");
  expectAccurate(silhouetteFromImage(image, tightEdges()), "8-bit sRGB, edge step 0.5", true);
  EXPECT_EQ(record.method, "noise");
  EXPECT_NEAR(record.threshold, 4.0 / 255 / 12.92, 1e-9);  // level 0 + 4 sigma of one code
}

TEST(SilhouetteThreshold, OtsuOnLogLuminanceFailsInEightBitSrgb) {
  // The defect the noise method fixes: Otsu's split of the log-luminance
  // histogram falls between the backdrop's codes 0 and 1, so the dithered
  // backdrop is taken for the object.
  SilhouetteOptions options;
  options.method = ThresholdMethod::OtsuLog;
  Mask mask = silhouetteFromImage(as8BitSrgb(cleanImage(), 9), options);
  MaskError e = compare(mask, trueMask());
  EXPECT_LT(e.iou, 0.5);
  EXPECT_EQ(diagnoseMask(mask), MaskProblem::TouchesAllBorders);
}

TEST(SilhouetteThreshold, TheBrightestOfSeveralLightsShowsWhatTheOwnFlashLeavesDark) {
  // The own flash lights the large disc and leaves the small one at half the
  // noise; a second light shows the small one, a third lights nothing.
  Rng rng(10);
  auto lit = [&](bool big, bool small) {
    Plane plane(kW, kH);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        double sum = 0;
        for (int sy = 0; sy < 4; ++sy)
          for (int sx = 0; sx < 4; ++sx) {
            double px = x - 0.5 + (sx + 0.5) / 4, py = y - 0.5 + (sy + 0.5) / 4;
            if (!inShape(px, py)) continue;
            bool inBig = std::hypot(px - 85, py - 78) < 45;
            sum += inBig ? (big ? 0.05 : 2.5e-4) : (small ? 0.05 : 2.5e-4);
          }
        plane.at(x, y) = float(sum / 16 + 5e-4 * gaussian(rng));
      }
    return plane;
  };
  LightStack stack;
  stack.lightIds = {0, 1, 2};
  stack.planes = {lit(true, false), lit(false, true), lit(false, false)};
  stack.brightest = stack.planes[0];
  for (size_t k = 1; k < stack.planes.size(); ++k)
    for (size_t i = 0; i < stack.brightest.values.size(); ++i)
      stack.brightest.values[i] = std::max(stack.brightest.values[i], stack.planes[k].values[i]);
  SilhouetteOptions options;
  CameraThreshold record;
  Mask all = thresholdStack(stack, options, nullptr, record);
  cleanMask(all, options);
  expectAccurate(all, "three lights");
  EXPECT_EQ(record.lights, 3);

  LightStack own;
  own.lightIds = {0};
  own.planes = {stack.planes[0]};
  own.brightest = stack.planes[0];
  Mask alone = thresholdStack(own, options, nullptr, record);
  cleanMask(alone, options);
  MaskError e = compare(alone, trueMask());
  EXPECT_GT(e.missing, 1000u);  // the small disc, about 1,800 px
}

TEST(SilhouetteThreshold, HysteresisKeepsFaintPartsJoinedToBrightOnes) {
  Plane plane(20, 10, 0.f);
  for (int x = 2; x < 18; ++x) plane.at(x, 5) = x < 6 ? 1.f : 0.3f;  // bright head, faint tail
  plane.at(10, 1) = 0.3f;                                             // faint speck alone
  Mask m = hysteresisThreshold(plane, 0.2, 0.5);
  for (int x = 2; x < 18; ++x) EXPECT_EQ(m.at(x, 5), 1) << x;
  EXPECT_EQ(m.at(10, 1), 0);
}

TEST(SilhouetteThreshold, EdgeStepTrimsPartlyCoveredRimPixels) {
  // A disc with a one-pixel halo of a quarter of its level: the step at
  // one half drops the halo, at a tenth keeps it.
  Plane plane(40, 40, 0.f);
  Mask disc(40, 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) disc.at(x, y) = std::hypot(x - 20, y - 20) < 10;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      bool near = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = x + dx, yy = y + dy;
          near |= xx >= 0 && yy >= 0 && xx < 40 && yy < 40 && disc.at(xx, yy);
        }
      plane.at(x, y) = disc.at(x, y) ? 1.f : near ? 0.25f : 0.f;
    }
  Mask halo = thresholdPlane(plane, 0.1);
  Mask trimmed = halo;
  refineMaskEdges(plane, trimmed, 0, 0.5);
  EXPECT_EQ(trimmed.pixels, disc.pixels);
  Mask kept = halo;
  refineMaskEdges(plane, kept, 0, 0.1);
  EXPECT_EQ(kept.pixels, halo.pixels);
}

}  // namespace
}  // namespace dome::recon
