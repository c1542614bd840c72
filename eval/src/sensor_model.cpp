#include "dome/eval/sensor_model.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <algorithm>
#include <cmath>

namespace dome {

std::string SensorModel::fileExtension() const {
  switch (quantisation) {
    case Quantisation::Srgb8: return ".png";
    case Quantisation::Linear16: return ".tif";
    case Quantisation::None: break;
  }
  return ".exr";
}

SensorModel::Quantisation quantisationFromName(const std::string& name) {
  if (name == "none") return SensorModel::Quantisation::None;
  if (name == "srgb8") return SensorModel::Quantisation::Srgb8;
  if (name == "linear16") return SensorModel::Quantisation::Linear16;
  throw InputError("unknown quantisation '" + name + "' (none, srgb8 or linear16)");
}

uint64_t samplePoisson(double mean, Rng& rng) {
  if (mean <= 0) return 0;
  if (mean < 30) {
    // Knuth: multiply uniforms until the product drops below e^-mean.
    double limit = std::exp(-mean), product = 1.0;
    uint64_t k = 0;
    for (;;) {
      product *= rng.uniformDouble();
      if (product <= limit) return k;
      ++k;
    }
  }
  // Hörmann (1993), "The transformed rejection method for generating Poisson random variables".
  const double slam = std::sqrt(mean), loglam = std::log(mean);
  const double b = 0.931 + 2.53 * slam, a = -0.059 + 0.02483 * b;
  const double invalpha = 1.1239 + 1.1328 / (b - 3.4), vr = 0.9277 - 3.6224 / (b - 2);
  for (;;) {
    double u = rng.uniformDouble() - 0.5, v = rng.uniformDouble();
    double us = 0.5 - std::abs(u);
    double k = std::floor((2 * a / us + b) * u + mean + 0.43);
    if (us >= 0.07 && v <= vr) return uint64_t(k);
    if (k < 0 || (us < 0.013 && v > us)) continue;
    if (std::log(v) + std::log(invalpha) - std::log(a / (us * us) + b) <= -mean + k * loglam - std::lgamma(k + 1))
      return uint64_t(k);
  }
}

void applySensor(const SensorModel& sensor, Image& image, uint64_t seed, uint64_t stream) {
  const size_t n = image.pixels.size();
  #pragma omp parallel for schedule(static)
  for (long row = 0; row < long(image.height); ++row) {
    // One stream per row: the noise does not depend on how rows are shared among threads.
    Rng rng(hashSeed(seed, stream, uint64_t(row)), stream);
    size_t begin = size_t(row) * image.width * 3, end = std::min(n, begin + size_t(image.width) * 3);
    for (size_t i = begin; i < end; ++i) {
      double x = double(image.pixels[i]) * sensor.exposure;
      if (sensor.noise) {
        double electrons = double(samplePoisson(std::max(0.0, x) * sensor.fullWellElectrons, rng));
        // Box-Muller for the read noise.
        double u1 = std::max(1e-300, rng.uniformDouble()), u2 = rng.uniformDouble();
        double gaussian = std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
        x = electrons / sensor.fullWellElectrons + sensor.readNoise * gaussian;
      }
      float v = float(x);
      switch (sensor.quantisation) {
        case SensorModel::Quantisation::None: break;
        case SensorModel::Quantisation::Srgb8:
          v = linearFromSrgb(std::round(srgbFromLinear(std::clamp(v, 0.f, 1.f)) * 255.f) / 255.f);
          break;
        case SensorModel::Quantisation::Linear16:
          v = std::round(std::clamp(v, 0.f, 1.f) * 65535.f) / 65535.f;
          break;
      }
      image.pixels[i] = v;
    }
  }
}

}  // namespace dome
