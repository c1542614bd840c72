// A holder plate under the object: a matte plane at z = height (the
// capture format's sample holder at z = 0) that the flashes light, so that
// it is no darker than the object and a threshold keeps it. The dome says
// where it is and how it is lit: the pixel whose ray meets the plane at P
// would show, if nothing stood in front, a Lambertian surface's radiance
// L_l = a S_l under light l, with S_l the light's irradiance at P (I cos / d^2
// for a point light) and a = albedo / pi. One value of a fits the plate's
// pixels in every camera; over a camera's lights a plate pixel follows S_l
// (darker only where the object shadows it), an object's pixel does not.
#pragma once
#include "dome/datasets/capture.h"
#include "dome/recon/light_stack.h"
#include "dome/recon/mask.h"

#include <string>
#include <vector>

namespace dome::recon {

enum class HolderMode { Auto, Off, Plane };
// "auto", "off" or "plane"; InputError for another name.
HolderMode parseHolderMode(const std::string& name);
const char* holderModeName(HolderMode mode);

struct HolderOptions {
  HolderMode mode = HolderMode::Auto;  // auto: look for the plate, use it when it is there
  double height = 0;                   // the plane z = height (world metres)
  double tolerance = 0.1;              // a pixel matches when |L - a S| <= tolerance a S + 3 sigma
  // Auto: the plate is there when in the median camera at least this share
  // of the bright pixels on the plane are the plate's and reach the dark or
  // the frame (PlatePixels; recon/README.md has the shares measured).
  double minShare = 0.25;
  // Px of plate kept beside the object's evidence, for a rim under a flash
  // may look like the plate; -1: 2 with fewer than 3 lights, 0 with more
  // (other lights graze the rim and show it brighter than the plate).
  int margin = -1;
};

// The histogram of L / S under a camera's own flash over the bright pixels
// whose ray meets the plane (log bins of 1%).
class PlateRatioHistogram {
 public:
  PlateRatioHistogram();
  void add(double ratio);
  void merge(const PlateRatioHistogram& other);
  // The ratio whose tolerance window holds the most samples, and their share.
  std::pair<double, double> mode(double tolerance) const;
  // The share of the samples within the tolerance window around `ratio`.
  double shareNear(double ratio, double tolerance) const;
  size_t samples() const { return samples_; }

 private:
  std::vector<uint32_t> bins_;
  size_t samples_ = 0;
};

// A real plate is no perfect Lambertian: a rough one grows brighter toward
// grazing light (Cycles' Principled BSDF by 1.4x at 15 degrees under a
// flash at the lens). So a is measured from the capture as a function of
// the incidence: per band of cos(theta) of width 1/8, its own histogram.
constexpr int kIncidenceBands = 8;
struct PlateRatios {
  std::vector<PlateRatioHistogram> bands = std::vector<PlateRatioHistogram>(kIncidenceBands);
  size_t samples() const;
  void merge(const PlateRatios& other);
};

struct HolderReport {
  HolderMode mode = HolderMode::Off;
  bool present = false;
  double ratio = 0;    // a = albedo / pi of the plate, in luminance: the pooled mode over all incidences
  std::vector<double> bandRatio;  // a per incidence band (the overall mode where a band has few samples)
  double share = 0;    // median over the cameras of PlatePixels::share
  size_t samples = 0;  // bright plane pixels counted
  // a at an incidence cosine: linear between the bands' centres.
  double ratioAt(double cosine) const;
};
// The plate's albedo from each camera's ratios (`present` is left to the
// caller: it needs the plate pixels, holderPixels).
HolderReport findHolder(const std::vector<PlateRatios>& cameras, const HolderOptions& options);

// The plane's shading in one camera: the irradiance factor S of each light of
// the stack at the plane point of each pixel (0 where the ray misses the
// plane, the light is below it, or it lies behind the camera), and the
// cosine of its incidence.
struct PlateShading {
  int width = 0, height = 0;
  std::vector<std::vector<float>> irradiance;  // per light of the stack, per pixel
  std::vector<std::vector<float>> cosine;      // per light of the stack, per pixel
};
PlateShading plateShading(const Rig& rig, const Camera& camera, const std::vector<int>& lightIds, double height);

// Adds the own-flash ratios of the bright pixels on the plane.
void addPlateRatios(const LightStack& stack, const PlateShading& shading, const Mask& bright, PlateRatios& ratios);

// The plate's pixels in one camera: bright pixels that match a S under the
// own flash within tolerance a S + noise (a at the light's incidence), and
// under every other significant light (S at least a fifth of the pixel's
// largest) are lit as the plate (a S within 1 + tolerance and 1 - 3
// tolerance: off the lens's axis a rough plate reflects less back) or lie in
// a shadow (at most half of a S); at least
// `margin` px from the bright pixels that do not match (these opened by 1 px:
// noise and the plate's far edge mixed with the backdrop are no evidence of
// the object).
struct PlatePixels {
  Mask all;       // all of them
  Mask reaching;  // those in regions that reach a dark pixel or the frame
  // reaching over the bright pixels on the plane: a plate runs out under the
  // backdrop or past the frame; object pixels that match by chance (a
  // convex object's face under its flash) lie inside its bright silhouette.
  double share = 0;
};
PlatePixels holderPixels(const LightStack& stack, const PlateShading& shading, const Mask& bright,
                         const HolderReport& holder, const HolderOptions& options, double noise);

}  // namespace dome::recon
