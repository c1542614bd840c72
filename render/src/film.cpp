#include "dome/render/film.h"

#include <algorithm>
#include <cmath>

namespace dome::render {

Film::Film(int w, int h, bool aovs) : width(w), height(h), color(w, h) {
  if (aovs) albedo = Image(w, h), normal = Image(w, h), depth = Image(w, h), variance = Image(w, h);
}

void writeFilmExr(const std::filesystem::path& path, const Film& film, const ExrOutput& options) {
  ExrOptions exr;
  exr.half = options.half;
  std::vector<ImageLayer> layers;
  if (options.aovs && film.hasAovs())
    layers = {{"albedo", &film.albedo}, {"normal", &film.normal}, {"depth", &film.depth}, {"variance", &film.variance}};
  writeExr(path, film.color, exr, layers);
}

Image toneMap(const Image& linear, const ToneMapping& mapping) {
  Image out = linear;
  float gain = std::exp2(mapping.exposureStops);
  for (float& v : out.pixels) {
    float x = std::max(0.f, v * gain);
    if (mapping.curve == ToneCurve::Filmic) x = (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
    v = std::clamp(std::isfinite(x) ? x : 1.f, 0.f, 1.f);
  }
  return out;
}

void writeFilmPng(const std::filesystem::path& path, const Image& linear, const ToneMapping& mapping) {
  writePngSrgb(path, toneMap(linear, mapping), 0.0);
}

}  // namespace dome::render
