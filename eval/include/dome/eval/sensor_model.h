// The camera sensor of a synthetic capture: exposure, Poisson-Gaussian noise
// (shot noise of `fullWellElectrons` at saturation, Gaussian read noise) and
// quantisation to 8-bit sRGB or 16-bit linear, as a real dome's cameras record.
//
// A linear radiance L becomes x = L * exposure (1 = saturation), then
//   electrons ~ Poisson(x * fullWell), value = electrons / fullWell + N(0, readNoise^2),
// so E[value] = x and Var[value] = x / fullWell + readNoise^2 (before clipping
// to [0, 1] and quantisation). rig.json's images.scale is 1 / exposure.
#pragma once
#include "dome/datasets/image.h"

#include <cstdint>
#include <string>

namespace dome {

struct SensorModel {
  enum class Quantisation { None, Srgb8, Linear16 };
  double exposure = 1.0;            // radiance to sensor value: 1 saturates
  bool noise = false;
  double fullWellElectrons = 20000;
  double readNoise = 0.002;          // standard deviation, in units of saturation
  Quantisation quantisation = Quantisation::None;

  bool isIdentity() const { return exposure == 1.0 && !noise && quantisation == Quantisation::None; }
  // File extension and capture encoding the quantisation implies.
  std::string fileExtension() const;  // ".exr", ".png" or ".tif"
  bool srgbEncoded() const { return quantisation == Quantisation::Srgb8; }
};

SensorModel::Quantisation quantisationFromName(const std::string& name);  // none | srgb8 | linear16

// Apply the sensor to a radiance image in place. The result is in sensor
// units (multiply by 1 / exposure for radiance); quantised values are left
// on their grid (k / 255 after the sRGB curve, or k / 65535), as the file
// will store them. Noise is seeded per (seed, stream, pixel).
void applySensor(const SensorModel& sensor, Image& image, uint64_t seed, uint64_t stream);

// A Poisson variate of mean `mean` (Knuth's method below 30, Hörmann's PTRS
// transformed rejection above), from a uniform source.
class Rng;
uint64_t samplePoisson(double mean, Rng& rng);

}  // namespace dome
