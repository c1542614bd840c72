#include "dome/eval/ciede2000.h"

#include <Eigen/Dense>
#include <cmath>

namespace dome::eval {
namespace {

constexpr double kPi = 3.14159265358979323846;
double radians(double degrees) { return degrees * kPi / 180.0; }
double degrees(double radians) { return radians * 180.0 / kPi; }

const Eigen::Matrix3d& xyzFromLinearSrgb() {
  static const Eigen::Matrix3d m = (Eigen::Matrix3d() << 0.4124, 0.3576, 0.1805,  //
                                    0.2126, 0.7152, 0.0722,                        //
                                    0.0193, 0.1192, 0.9505)
                                       .finished();
  return m;
}

double labF(double t) {
  constexpr double delta = 6.0 / 29.0;
  return t > delta * delta * delta ? std::cbrt(t) : t / (3 * delta * delta) + 4.0 / 29.0;
}

// Hue angle in degrees in [0, 360); 0 for the achromatic a = b = 0.
double hueDegrees(double b, double a) {
  if (a == 0 && b == 0) return 0;
  double h = degrees(std::atan2(b, a));
  return h < 0 ? h + 360 : h;
}

double pow7(double x) { return x * x * x * x * x * x * x; }

}  // namespace

Lab labFromLinearSrgb(const Eigen::Vector3d& rgb) {
  static const Eigen::Vector3d white = xyzFromLinearSrgb() * Eigen::Vector3d::Ones();
  const Eigen::Vector3d xyz = xyzFromLinearSrgb() * rgb;
  const double fx = labF(xyz.x() / white.x()), fy = labF(xyz.y() / white.y()), fz = labF(xyz.z() / white.z());
  return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

double ciede2000(const Lab& x, const Lab& y, double kL, double kC, double kH) {
  const double c7 = pow7(25.0);
  // Step 1: a' stretched by G, which depends on the mean chroma.
  const double cMean = 0.5 * (std::hypot(x.a, x.b) + std::hypot(y.a, y.b));
  const double g = 0.5 * (1 - std::sqrt(pow7(cMean) / (pow7(cMean) + c7)));
  const double a1 = (1 + g) * x.a, a2 = (1 + g) * y.a;
  const double c1 = std::hypot(a1, x.b), c2 = std::hypot(a2, y.b);
  const double h1 = hueDegrees(x.b, a1), h2 = hueDegrees(y.b, a2);

  // Step 2: differences; the hue difference is zero when either colour is achromatic.
  const double dL = y.L - x.L, dC = c2 - c1;
  double dh = 0;
  if (c1 * c2 != 0) {
    dh = h2 - h1;
    if (dh > 180) dh -= 360;
    else if (dh < -180) dh += 360;
  }
  const double dH = 2 * std::sqrt(c1 * c2) * std::sin(radians(dh) / 2);

  // Step 3: means (the hue mean wraps around 360), weights and the rotation term.
  const double lMean = 0.5 * (x.L + y.L), cpMean = 0.5 * (c1 + c2);
  double hMean = h1 + h2;
  if (c1 * c2 != 0) {
    if (std::abs(h1 - h2) <= 180) hMean = 0.5 * (h1 + h2);
    else if (h1 + h2 < 360) hMean = 0.5 * (h1 + h2 + 360);
    else hMean = 0.5 * (h1 + h2 - 360);
  }
  const double t = 1 - 0.17 * std::cos(radians(hMean - 30)) + 0.24 * std::cos(radians(2 * hMean)) +
                   0.32 * std::cos(radians(3 * hMean + 6)) - 0.20 * std::cos(radians(4 * hMean - 63));
  const double dTheta = 30 * std::exp(-std::pow((hMean - 275) / 25, 2));
  const double rC = 2 * std::sqrt(pow7(cpMean) / (pow7(cpMean) + c7));
  const double l50 = (lMean - 50) * (lMean - 50);
  const double sL = 1 + 0.015 * l50 / std::sqrt(20 + l50);
  const double sC = 1 + 0.045 * cpMean;
  const double sH = 1 + 0.015 * cpMean * t;
  const double rT = -std::sin(radians(2 * dTheta)) * rC;

  const double lTerm = dL / (kL * sL), cTerm = dC / (kC * sC), hTerm = dH / (kH * sH);
  return std::sqrt(lTerm * lTerm + cTerm * cTerm + hTerm * hTerm + rT * cTerm * hTerm);
}

}  // namespace dome::eval
