// False colours for error maps and error-coloured meshes: matplotlib's
// viridis (perceptually uniform, monotonic lightness, readable in grey and by
// colour-blind readers), sampled at 17 evenly spaced points and interpolated
// linearly in sRGB. Value lo maps to dark purple, hi to yellow; values
// outside [lo, hi] are clamped.
#pragma once
#include "dome/datasets/image.h"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace dome::eval {

// sRGB-encoded colour in [0, 1]^3 of t in [0, 1] (clamped; NaN gives black).
Eigen::Vector3f viridis(double t);

// A w x h false-colour image of per-pixel values over [lo, hi], as linear
// RGB ready for writePngSrgb; pixels outside a non-empty mask (0 there) and
// NaN values are black.
Image falseColorImage(const std::vector<float>& values, int width, int height, double lo, double hi,
                      const std::vector<uint8_t>& mask = {});

}  // namespace dome::eval
