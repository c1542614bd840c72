// CIELAB and the CIEDE2000 colour difference (CIE 142-2001), implemented as
// in Sharma, Wu & Dalal, "The CIEDE2000 Color-Difference Formula:
// Implementation Notes, Supplementary Test Data, and Mathematical
// Observations", Color Res. Appl. 30(1), 2005, and tested against its 34 pairs.
#pragma once
#include <Eigen/Core>

namespace dome::eval {

struct Lab {
  double L = 0, a = 0, b = 0;
};

// CIELAB of a linear sRGB colour (IEC 61966-2-1 primaries, D65): XYZ by the
// sRGB matrix, white point its image of (1, 1, 1), so RGB white is L = 100, a = b = 0.
Lab labFromLinearSrgb(const Eigen::Vector3d& rgb);

// Delta E 2000 with parametric factors kL = kC = kH = 1 unless given.
double ciede2000(const Lab& first, const Lab& second, double kL = 1, double kC = 1, double kH = 1);

}  // namespace dome::eval
