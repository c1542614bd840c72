// Lambert plus one anisotropic GGX lobe (Trowbridge-Reitz distribution,
// height-correlated Smith masking, no Fresnel: the specular colour ks takes
// it), as the stored quantity f_r * cos(theta_l). Templated on the scalar so
// Ceres can differentiate it.
#pragma once
#include <Eigen/Core>

#include <cmath>

namespace dome::btf {

struct AnalyticMaterial {
  Eigen::Vector3f kd = Eigen::Vector3f::Constant(0.5f);  // Lambert albedo
  Eigen::Vector3f ks = Eigen::Vector3f::Zero();          // GGX lobe scale
  float alphaX = 0.3f, alphaY = 0.3f;                    // GGX roughness along tangent x and y
};

namespace detail {
template <typename T>
T smithLambda(const T& x, const T& y, const T& z, const T& ax, const T& ay) {
  using std::sqrt;
  T t2 = (ax * ax * x * x + ay * ay * y * y) / (z * z);
  return (sqrt(T(1) + t2) - T(1)) * T(0.5);
}
}  // namespace detail

// The GGX lobe's f_r * cos(theta_l) for ks = 1 (l, v: local unit vectors).
template <typename T>
T ggxLobeCos(const T* l, const T* v, const T& ax, const T& ay) {
  using std::sqrt;
  if (!(l[2] > T(0)) || !(v[2] > T(0))) return T(0);
  T hx = l[0] + v[0], hy = l[1] + v[1], hz = l[2] + v[2];
  T hn = sqrt(hx * hx + hy * hy + hz * hz);
  hx /= hn;
  hy /= hn;
  hz /= hn;
  T s = hx * hx / (ax * ax) + hy * hy / (ay * ay) + hz * hz;
  T d = T(1) / (T(M_PI) * ax * ay * s * s);
  T g = T(1) / (T(1) + detail::smithLambda(l[0], l[1], l[2], ax, ay) + detail::smithLambda(v[0], v[1], v[2], ax, ay));
  return d * g / (T(4) * v[2]);
}

// One channel of the stored quantity for Lambert kd plus GGX ks.
template <typename T>
T analyticAbrdfCos(const T* l, const T* v, const T& kd, const T& ks, const T& ax, const T& ay) {
  if (!(l[2] > T(0)) || !(v[2] > T(0))) return T(0);
  return kd * T(M_1_PI) * l[2] + ks * ggxLobeCos(l, v, ax, ay);
}

Eigen::Vector3f evaluateAnalytic(const AnalyticMaterial& m, const Eigen::Vector3f& light, const Eigen::Vector3f& view);

}  // namespace dome::btf
