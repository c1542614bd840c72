// A rendered image with its AOVs, and how it is written: linear EXR (half or
// float, AOVs as layers "albedo.R", "normal.R", "depth.R", "variance.R") and
// a tone-mapped 8-bit sRGB PNG.
#pragma once
#include "dome/datasets/image.h"

#include <filesystem>

namespace dome::render {

struct Film {
  int width = 0, height = 0;
  int samplesPerPixel = 0;
  Image color;     // mean radiance per pixel
  Image albedo;    // first-hit material albedo (mean)
  Image normal;    // first-hit shading normal, world space, as faced toward the camera (mean)
  Image depth;     // first-hit distance along the ray, 0 for misses (all channels)
  Image variance;  // variance of the pixel mean, per channel (sample variance / n)

  Film() = default;
  Film(int w, int h, bool aovs);
  bool hasAovs() const { return !albedo.empty(); }
};

struct ExrOutput {
  bool half = false;
  bool aovs = true;
};
void writeFilmExr(const std::filesystem::path& path, const Film& film, const ExrOutput& options = {});

enum class ToneCurve {
  Clamp,   // linear, clipped at 1
  Filmic,  // Narkowicz's fit of the ACES filmic curve (a soft shoulder)
};
struct ToneMapping {
  float exposureStops = 0;
  ToneCurve curve = ToneCurve::Clamp;
};
// Linear display values in [0, 1] (the sRGB curve is applied by the PNG writer).
Image toneMap(const Image& linear, const ToneMapping& mapping);
void writeFilmPng(const std::filesystem::path& path, const Image& linear, const ToneMapping& mapping = {});

}  // namespace dome::render
