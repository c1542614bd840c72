#include "dome/recon/silhouette_threshold.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace dome::recon {

Plane luminancePlane(const Image& image) {
  Plane plane(image.width, image.height);
  for (size_t i = 0; i < plane.values.size(); ++i) plane.values[i] = float(luminance(&image.pixels[i * 3]));
  return plane;
}

double quantisationStep(const Image& image, double scale) {
  // Up to 100,000 nonzero channel values, evenly spread over the image.
  std::vector<float> values;
  size_t stride = std::max<size_t>(1, image.pixels.size() / 100000);
  for (size_t i = 0; i < image.pixels.size(); i += stride)
    if (image.pixels[i] != 0.f) values.push_back(float(image.pixels[i] / scale));
  if (values.size() < 16) return 0;
  // Stored as codes of 8 or 16 bits, linear or through the sRGB curve: then
  // (nearly) every value is a code. The step in linear units is that at the
  // dark end, where the backdrop lies.
  struct Grid {
    double levels;
    bool srgb;
  };
  for (Grid g : {Grid{255, true}, Grid{255, false}, Grid{65535, true}, Grid{65535, false}}) {
    size_t onGrid = 0;
    for (float v : values) {
      double code = (g.srgb ? double(srgbFromLinear(v)) : double(v)) * g.levels;
      onGrid += std::abs(code - std::round(code)) < 0.02;
    }
    if (onGrid >= size_t(0.99 * double(values.size())))
      return scale * (g.srgb ? 1 / (g.levels * 12.92) : 1 / g.levels);
  }
  return 0;
}

BackdropNoise estimateBackdropNoise(const Plane& plane, double step) {
  const size_t n = plane.values.size();
  if (n == 0) throw InputError("empty image");
  std::vector<float> sorted(plane.values);
  std::sort(sorted.begin(), sorted.end());
  BackdropNoise noise;
  size_t count = std::max<size_t>(1, n / 20);
  std::vector<float> deviation;
  for (int iteration = 0; iteration < 50; ++iteration) {
    noise.level = sorted[(count - 1) / 2];
    deviation.resize(count);
    for (size_t i = 0; i < count; ++i) deviation[i] = std::abs(sorted[i] - float(noise.level));
    std::nth_element(deviation.begin(), deviation.begin() + (count - 1) / 2, deviation.end());
    double mad = 1.4826 * deviation[(count - 1) / 2];
    noise.sigma = std::sqrt(mad * mad + step * step);
    noise.pixels = count;
    double clip = noise.level + 3 * noise.sigma;
    size_t next = size_t(std::upper_bound(sorted.begin(), sorted.end(), float(clip)) - sorted.begin());
    next = std::max<size_t>(next, 1);
    if (next == count) break;
    count = next;
  }
  return noise;
}

Mask thresholdPlane(const Plane& plane, double threshold) {
  Mask mask(plane.width, plane.height);
  for (size_t i = 0; i < mask.pixels.size(); ++i) mask.pixels[i] = plane.values[i] > threshold;
  return mask;
}

Mask thresholdLuminance(const Image& image, double threshold) { return thresholdPlane(luminancePlane(image), threshold); }

Mask hysteresisThreshold(const Plane& plane, double low, double high) {
  const int w = plane.width, h = plane.height;
  Mask mask(w, h);
  std::vector<int> stack;
  for (size_t start = 0; start < plane.values.size(); ++start) {
    if (mask.pixels[start] || !(plane.values[start] > high)) continue;
    mask.pixels[start] = 1;
    stack.assign(1, int(start));
    while (!stack.empty()) {
      int p = stack.back();
      stack.pop_back();
      int x = p % w, y = p / w;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          size_t q = size_t(yy) * w + xx;
          if (!mask.pixels[q] && plane.values[q] > low) mask.pixels[q] = 1, stack.push_back(int(q));
        }
    }
  }
  return mask;
}

void refineMaskEdges(const Plane& plane, Mask& mask, double level, double fraction) {
  if (!(fraction > 0)) return;
  const int w = mask.width, h = mask.height;
  // Depth 0 outside, 1 on the boundary (an outside 8-neighbour in the frame:
  // an object the frame cuts keeps its cut edge), 2 deeper.
  std::vector<uint8_t> depth(mask.pixels.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!mask.at(x, y)) continue;
      bool boundary = false;
      for (int dy = -1; dy <= 1 && !boundary; ++dy)
        for (int dx = -1; dx <= 1 && !boundary; ++dx) {
          int xx = x + dx, yy = y + dy;
          boundary = xx >= 0 && yy >= 0 && xx < w && yy < h && !mask.at(xx, yy);
        }
      depth[size_t(y) * w + x] = boundary ? 1 : 2;
    }
  std::vector<size_t> drop;
  std::vector<float> inner;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      size_t i = size_t(y) * w + x;
      if (depth[i] != 1) continue;
      inner.clear();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          size_t q = size_t(yy) * w + xx;
          if (depth[q] == 2) inner.push_back(plane.values[q]);
        }
      if (inner.empty()) continue;  // a structure one or two pixels thin: nothing to compare with
      std::nth_element(inner.begin(), inner.begin() + inner.size() / 2, inner.end());
      double reference = double(inner[inner.size() / 2]) - level;
      if (reference > 0 && double(plane.values[i]) - level < fraction * reference) drop.push_back(i);
    }
  for (size_t i : drop) mask.pixels[i] = 0;
}

Mask noiseThreshold(const Plane& plane, const BackdropNoise& noise, const NoiseThresholdOptions& options) {
  Mask mask = hysteresisThreshold(plane, noise.level + options.grow * noise.sigma, noise.level + options.seed * noise.sigma);
  refineMaskEdges(plane, mask, noise.level, options.edgeFraction);
  return mask;
}

double otsuLogThreshold(const Plane& plane) {
  size_t n = plane.values.size();
  if (n == 0) throw InputError("empty image");
  double maxY = 0;
  for (float v : plane.values) maxY = std::max(maxY, double(v));
  if (!(maxY > 0)) return std::numeric_limits<double>::infinity();  // all black: nothing is inside
  // Dark pixels are clamped to 1e-6 of the maximum, so exact black does not
  // stretch the histogram to -inf and still forms the "outside" class.
  const double floorY = maxY * 1e-6;
  const double lo = std::log(floorY), hi = std::log(maxY);
  constexpr int kBins = 256;
  std::array<double, kBins> histogram{};
  for (float v : plane.values) {
    double l = std::log(std::max(double(v), floorY));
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

double otsuLogLuminanceThreshold(const Image& image) { return otsuLogThreshold(luminancePlane(image)); }

}  // namespace dome::recon
