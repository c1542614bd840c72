#include "dome/eval/sensor_model.h"

#include <gtest/gtest.h>
#include <cmath>

#include "dome/datasets/random.h"

using namespace dome;

TEST(SensorModel, PoissonVariatesHaveTheirMeanAndVariance) {
  for (double mean : {0.5, 4.0, 29.0, 31.0, 400.0, 20000.0}) {
    Rng rng(17, uint64_t(mean * 10));
    const int n = 100000;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; ++i) {
      double k = double(samplePoisson(mean, rng));
      sum += k;
      sum2 += k * k;
    }
    double m = sum / n, var = sum2 / n - m * m;
    // Standard errors: sqrt(mean / n) for the mean, about mean * sqrt(2 / n) for the variance.
    EXPECT_NEAR(m, mean, 5 * std::sqrt(mean / n)) << mean;
    EXPECT_NEAR(var, mean, 5 * mean * std::sqrt(2.0 / n) + 5 * std::sqrt(mean / n)) << mean;
  }
}

TEST(SensorModel, NoiseHasTheClaimedMeanAndVariance) {
  SensorModel sensor;
  sensor.exposure = 2.0;
  sensor.noise = true;
  sensor.fullWellElectrons = 5000;
  sensor.readNoise = 0.01;
  const float radiance = 0.15f;  // x = 0.3 after exposure
  Image image(400, 250, radiance);
  applySensor(sensor, image, 7, 3);
  double sum = 0, sum2 = 0;
  for (float v : image.pixels) sum += v, sum2 += double(v) * v;
  double n = double(image.pixels.size());
  double mean = sum / n, var = sum2 / n - mean * mean;
  double expectedVar = 0.3 / 5000 + 0.01 * 0.01;
  EXPECT_NEAR(mean, 0.3, 5 * std::sqrt(expectedVar / n));
  EXPECT_NEAR(var, expectedVar, 5 * expectedVar * std::sqrt(2.0 / n));
}

TEST(SensorModel, NoiseIsDeterministicPerSeedAndStream) {
  SensorModel sensor;
  sensor.noise = true;
  Image a(64, 32, 0.4f), b(64, 32, 0.4f), c(64, 32, 0.4f);
  applySensor(sensor, a, 1, 2);
  applySensor(sensor, b, 1, 2);
  applySensor(sensor, c, 1, 3);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_NE(a.pixels, c.pixels);
}

TEST(SensorModel, QuantisationLandsOnTheFileGrid) {
  SensorModel srgb;
  srgb.quantisation = SensorModel::Quantisation::Srgb8;
  Image image(256, 1);
  for (int x = 0; x < 256; ++x)
    for (int c = 0; c < 3; ++c) image.at(x, 0)[c] = x / 300.f;
  Image quantised = image;
  applySensor(srgb, quantised, 0, 0);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    float code = srgbFromLinear(quantised.pixels[i]) * 255.f;
    EXPECT_NEAR(code, std::round(code), 1e-3f);
    EXPECT_NEAR(srgbFromLinear(quantised.pixels[i]), srgbFromLinear(image.pixels[i]), 0.5f / 255.f + 1e-6f);
  }
  SensorModel linear;
  linear.quantisation = SensorModel::Quantisation::Linear16;
  linear.exposure = 4.0;
  Image q16 = image;
  applySensor(linear, q16, 0, 0);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    float expected = std::min(1.f, image.pixels[i] * 4.f);
    EXPECT_NEAR(q16.pixels[i], expected, 0.5f / 65535.f + 1e-7f);
  }
  EXPECT_EQ(linear.fileExtension(), ".tif");
  EXPECT_TRUE(srgb.srgbEncoded());
}
