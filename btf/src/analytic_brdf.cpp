#include "dome/btf/analytic_brdf.h"

namespace dome::btf {

Eigen::Vector3f evaluateAnalytic(const AnalyticMaterial& m, const Eigen::Vector3f& light, const Eigen::Vector3f& view) {
  double l[3] = {light.x(), light.y(), light.z()}, v[3] = {view.x(), view.y(), view.z()};
  double lobe = ggxLobeCos(l, v, double(m.alphaX), double(m.alphaY));
  if (!(l[2] > 0) || !(v[2] > 0)) return Eigen::Vector3f::Zero();
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) out[c] = float(m.kd[c] * M_1_PI * l[2] + m.ks[c] * lobe);
  return out;
}

}  // namespace dome::btf
