// Where a camera's image leaves the backdrop. The default (`noise`) measures
// the backdrop's level and noise on the image itself and keeps what stands
// out of it (hysteresis between two multiples of the noise); `otsu-log`
// (Otsu's split of the log-luminance histogram, the old default) is kept by
// name. Both work on a luminance plane, which may combine several lights
// (light_stack.h).
#pragma once
#include "dome/datasets/image.h"
#include "dome/recon/mask.h"

#include <cstddef>
#include <vector>

namespace dome::recon {

// One float per pixel, row-major, top row first.
struct Plane {
  int width = 0, height = 0;
  std::vector<float> values;

  Plane() = default;
  Plane(int w, int h, float value = 0.f) : width(w), height(h), values(size_t(w) * h, value) {}
  float at(int x, int y) const { return values[size_t(y) * width + x]; }
  float& at(int x, int y) { return values[size_t(y) * width + x]; }
};

// Rec. 709 luminance of linear RGB.
inline double luminance(const float* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }
Plane luminancePlane(const Image& image);

// The step, in linear units at the dark end, of the codes an image was
// stored with: 8 or 16 bits, linear or through the sRGB curve, told by
// nearly all its nonzero values (divided by the capture's `scale`) lying on
// that grid (8-bit sRGB: 1/255/12.92 = 3.0e-4); 0 for float images.
double quantisationStep(const Image& image, double scale = 1);

// The backdrop's level and noise, from the darkest pixels of a plane: start
// with the darkest 5%, then repeatedly take every pixel at most 3 sigma above
// the median of the last set (sigma clipping from above) until the set stops
// changing, with sigma = sqrt((1.4826 MAD)^2 + step^2). The quantisation step
// counts as one sigma: an 8-bit backdrop of codes 0 and 1 has no MAD but is
// one code of noise, not none.
struct BackdropNoise {
  double level = 0;   // median of the final set
  double sigma = 0;
  size_t pixels = 0;  // size of the final set
};
BackdropNoise estimateBackdropNoise(const Plane& plane, double step);

// The noise method's settings: inside are the pixels above level + grow
// sigma that are 8-connected through such pixels to one above level + seed
// sigma (hysteresis: faint parts joined to bright ones are kept, specks of
// noise are not). The boundary so found includes the rim pixels a lens or
// pixel filter only partly covers, which is what a visual hull needs: masks
// that contain the object's projection (a mask cut at the pixel centres
// carves the object in the views where a surface point lies within half a
// pixel of the rim). `edgeFraction` > 0 trims them: a boundary pixel stays
// inside only when it reaches that fraction of the median of its inside
// neighbours that are away from the boundary (tighter masks, at the price
// of containment; see recon/README.md).
struct NoiseThresholdOptions {
  double grow = 4;           // sigmas above the level: the boundary threshold
  double seed = 10;          // sigmas above the level: a component must reach this somewhere
  double edgeFraction = 0;   // 0: keep the hysteresis boundary
};
Mask noiseThreshold(const Plane& plane, const BackdropNoise& noise, const NoiseThresholdOptions& options);
// The edge step alone (above): drops boundary pixels below `fraction` of
// their inner neighbours' median, measured from `level`.
void refineMaskEdges(const Plane& plane, Mask& mask, double level, double fraction);

// Otsu's threshold (maximum between-class variance) on the histogram of
// log-luminance, as a linear value; dark values are floored at 1e-6 of the
// maximum. Log because flash images span orders of magnitude between a dark
// rim and a bright highlight. It splits an 8-bit backdrop's codes 0 and 1
// from each other rather than the object from the backdrop.
double otsuLogThreshold(const Plane& plane);
double otsuLogLuminanceThreshold(const Image& image);

// Inside where the value exceeds the threshold.
Mask thresholdPlane(const Plane& plane, double threshold);
Mask thresholdLuminance(const Image& image, double threshold);
// Hysteresis: the pixels above `low` that are 8-connected through such pixels
// to one above `high`.
Mask hysteresisThreshold(const Plane& plane, double low, double high);

}  // namespace dome::recon
