#include "dome/recon/holder_plane.h"

#include "dome/datasets/error.h"
#include "mask_ops.h"

#include <algorithm>
#include <cmath>

namespace dome::recon {

HolderMode parseHolderMode(const std::string& name) {
  if (name == "auto") return HolderMode::Auto;
  if (name == "off") return HolderMode::Off;
  if (name == "plane") return HolderMode::Plane;
  throw InputError("--holder: expected auto, off or plane, got '" + name + "'");
}

const char* holderModeName(HolderMode mode) {
  switch (mode) {
    case HolderMode::Auto: return "auto";
    case HolderMode::Off: return "off";
    case HolderMode::Plane: return "plane";
  }
  return "?";
}

namespace {

// ln(ratio) from -30 to +10 in steps of 0.01: any radiance over irradiance
// a capture can give.
constexpr double kLogLow = -30, kLogStep = 0.01;
constexpr int kRatioBins = 4000;

}  // namespace

PlateRatioHistogram::PlateRatioHistogram() : bins_(kRatioBins, 0) {}

void PlateRatioHistogram::add(double ratio) {
  if (!(ratio > 0) || !std::isfinite(ratio)) return;
  int bin = int(std::floor((std::log(ratio) - kLogLow) / kLogStep));
  if (bin < 0 || bin >= kRatioBins) return;
  ++bins_[bin];
  ++samples_;
}

void PlateRatioHistogram::merge(const PlateRatioHistogram& other) {
  for (int b = 0; b < kRatioBins; ++b) bins_[b] += other.bins_[b];
  samples_ += other.samples_;
}

std::pair<double, double> PlateRatioHistogram::mode(double tolerance) const {
  if (samples_ == 0) return {0, 0};
  // Window of +-ln(1 + tolerance) around each bin, by a running sum.
  const int half = std::max(0, int(std::lround(std::log1p(tolerance) / kLogStep)));
  std::vector<uint64_t> prefix(kRatioBins + 1, 0);
  for (int b = 0; b < kRatioBins; ++b) prefix[b + 1] = prefix[b] + bins_[b];
  uint64_t best = 0;
  int bestBin = 0;
  for (int b = 0; b < kRatioBins; ++b) {
    int lo = std::max(0, b - half), hi = std::min(kRatioBins, b + half + 1);
    uint64_t count = prefix[hi] - prefix[lo];
    if (count > best) best = count, bestBin = b;
  }
  return {std::exp(kLogLow + (bestBin + 0.5) * kLogStep), double(best) / double(samples_)};
}

double PlateRatioHistogram::shareNear(double ratio, double tolerance) const {
  if (samples_ == 0 || !(ratio > 0)) return 0;
  const double half = std::log1p(tolerance);
  int lo = std::max(0, int(std::floor((std::log(ratio) - half - kLogLow) / kLogStep)));
  int hi = std::min(kRatioBins - 1, int(std::floor((std::log(ratio) + half - kLogLow) / kLogStep)));
  uint64_t count = 0;
  for (int b = lo; b <= hi; ++b) count += bins_[b];
  return double(count) / double(samples_);
}

size_t PlateRatios::samples() const {
  size_t n = 0;
  for (const PlateRatioHistogram& h : bands) n += h.samples();
  return n;
}

void PlateRatios::merge(const PlateRatios& other) {
  for (int b = 0; b < kIncidenceBands; ++b) bands[b].merge(other.bands[b]);
}

namespace {

int incidenceBand(double cosine) { return std::clamp(int(cosine * kIncidenceBands), 0, kIncidenceBands - 1); }

}  // namespace

double HolderReport::ratioAt(double cosine) const {
  if (bandRatio.empty()) return ratio;
  double x = std::clamp(cosine * kIncidenceBands - 0.5, 0.0, double(kIncidenceBands - 1));
  int b = std::min(int(x), kIncidenceBands - 2);
  double t = x - b;
  return (1 - t) * bandRatio[b] + t * bandRatio[b + 1];
}

HolderReport findHolder(const std::vector<PlateRatios>& cameras, const HolderOptions& options) {
  HolderReport report;
  report.mode = options.mode;
  PlateRatios pooled;
  for (const PlateRatios& r : cameras) pooled.merge(r);
  PlateRatioHistogram all;
  for (const PlateRatioHistogram& h : pooled.bands) all.merge(h);
  report.samples = all.samples();
  if (options.mode == HolderMode::Off || all.samples() == 0) return report;
  report.ratio = all.mode(options.tolerance).first;
  // A band's own mode where it has samples enough; it is taken near the
  // overall one (within a factor 2), so that a band the object fills does
  // not define the plate there.
  report.bandRatio.assign(kIncidenceBands, report.ratio);
  for (int b = 0; b < kIncidenceBands; ++b) {
    const PlateRatioHistogram& h = pooled.bands[b];
    if (h.samples() < 1000) continue;
    double mode = h.mode(options.tolerance).first;
    if (mode > 0.5 * report.ratio && mode < 2 * report.ratio) report.bandRatio[b] = mode;
  }
  return report;
}

PlateShading plateShading(const Rig& rig, const Camera& camera, const std::vector<int>& lightIds, double height) {
  PlateShading shading;
  shading.width = camera.width;
  shading.height = camera.height;
  const size_t n = size_t(camera.width) * camera.height;
  std::vector<const Light*> lights;
  for (int id : lightIds) lights.push_back(&rig.light(id));
  shading.irradiance.assign(lights.size(), std::vector<float>(n, 0.f));
  shading.cosine.assign(lights.size(), std::vector<float>(n, 0.f));
  auto lum = [](const Eigen::Vector3d& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      Ray ray = worldRayFromPixel(camera, Eigen::Vector2d(x, y));
      if (!(std::abs(ray.direction.z()) > 1e-12)) continue;
      double t = (height - ray.origin.z()) / ray.direction.z();
      if (!(t > 0)) continue;
      Eigen::Vector3d p = ray.origin + t * ray.direction;
      size_t i = size_t(y) * camera.width + x;
      for (size_t k = 0; k < lights.size(); ++k) {
        const Light& light = *lights[k];
        double s = 0, c = 0;
        if (light.type == Light::Type::Directional) {
          c = std::max(0.0, light.direction.normalized().z());
          s = lum(light.irradiance) * c;
        } else {
          Eigen::Vector3d d = light.position - p;
          double r = d.norm();
          if (d.z() > 0 && r > 0) c = d.z() / r, s = lum(light.intensity) * c / (r * r);
        }
        shading.cosine[k][i] = float(c);
        shading.irradiance[k][i] = float(s);
      }
    }
  return shading;
}

void addPlateRatios(const LightStack& stack, const PlateShading& shading, const Mask& bright, PlateRatios& ratios) {
  if (stack.planes.empty() || shading.irradiance.empty()) return;
  const std::vector<float>& own = stack.planes[0].values;
  const std::vector<float>& s = shading.irradiance[0];
  const std::vector<float>& c = shading.cosine[0];
  for (size_t i = 0; i < own.size(); ++i)
    if (bright.pixels[i] && s[i] > 0) ratios.bands[incidenceBand(c[i])].add(double(own[i]) / s[i]);
}

PlatePixels holderPixels(const LightStack& stack, const PlateShading& shading, const Mask& bright,
                         const HolderReport& holder, const HolderOptions& options, double noise) {
  const double tolerance = options.tolerance;
  const int w = bright.width, h = bright.height;
  const size_t n = bright.pixels.size(), lights = stack.planes.size();
  // Under its own flash a plate pixel matches a S; under each other light
  // it is lit (matches a S) or in the object's shadow (at most half of a S:
  // what the object reflects into its shadow). Brighter, or in between, is
  // the object's shading: a surface that faces away from a light is not dark
  // all at once, as a shadow is (a shadow's partly lit edge is thin, and the
  // opening below drops it).
  Mask matching(w, h);
  for (size_t i = 0; i < n; ++i) {
    if (!bright.pixels[i]) continue;
    double s0 = shading.irradiance[0][i];
    const double e0 = holder.ratioAt(shading.cosine[0][i]) * s0;
    if (!(s0 > 0) || std::abs(stack.planes[0].values[i] - e0) > tolerance * e0 + noise) continue;
    double sMax = s0;
    for (size_t k = 1; k < lights; ++k) sMax = std::max(sMax, double(shading.irradiance[k][i]));
    bool plate = true;
    for (size_t k = 1; k < lights && plate; ++k) {
      double s = shading.irradiance[k][i];
      if (s < 0.2 * sMax) continue;
      double l = stack.planes[k].values[i], expected = holder.ratioAt(shading.cosine[k][i]) * s;
      // The bands are measured under flashes at the lenses; a rough plate
      // reflects most back toward its light, so under a light beside the
      // lens it may be darker (Cycles' Principled plate by up to 20%), never
      // brighter: lit is down to 3 tolerances below a S.
      plate = (l <= (1 + tolerance) * expected + noise && l >= (1 - 3 * tolerance) * expected - noise) ||
              l <= 0.5 * expected + noise;
    }
    matching.pixels[i] = plate;
  }
  // The object's evidence (bright and not matching) keeps 2 px around it:
  // a rim under a flash dims toward the silhouette and passes through the
  // plate's shading there.
  // Evidence is what survives an opening of radius 1: not a pixel of noise,
  // nor the plate's far edge mixed with the backdrop.
  Mask evidence(w, h);
  for (size_t i = 0; i < n; ++i) evidence.pixels[i] = bright.pixels[i] && !matching.pixels[i];
  evidence = maskops::morph(maskops::morph(evidence, 1, false), 1, true);
  const int margin = options.margin >= 0 ? options.margin : lights >= 3 ? 0 : 2;
  Mask near = margin > 0 ? maskops::morph(evidence, margin, true) : evidence;
  Mask candidate(w, h);
  for (size_t i = 0; i < n; ++i) candidate.pixels[i] = matching.pixels[i] && !near.pixels[i];
  // Keep the regions that reach a dark pixel or the frame: the plate runs
  // out under the backdrop or past the frame; the object's pixels that
  // match by chance lie inside its bright silhouette.
  PlatePixels plate;
  plate.all = candidate;
  plate.reaching = candidate;
  maskops::removeComponents(plate.reaching, 1, [&](size_t, bool touchesBorder, const std::vector<int>& members) {
    if (touchesBorder) return false;
    for (int p : members) {
      int x = p % w, y = p / w;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = x + dx, yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < w && yy < h && !bright.at(xx, yy)) return false;
        }
    }
    return true;
  });
  size_t onPlane = 0;
  for (size_t i = 0; i < n; ++i) onPlane += bright.pixels[i] && shading.irradiance[0][i] > 0;
  plate.share = onPlane ? double(plate.reaching.insideCount()) / double(onPlane) : 0;
  return plate;
}

}  // namespace dome::recon
