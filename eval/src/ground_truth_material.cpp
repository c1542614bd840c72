#include "dome/eval/ground_truth_material.h"

#include <algorithm>
#include <cmath>

namespace dome::eval {

float etaFromF0(double f0) {
  double r = std::sqrt(std::clamp(f0, 0.0, 0.99));
  return float((1 + r) / (1 - r));
}

render::PlasticLobes lobesFromSvbrdf(const SvbrdfSample& s) {
  render::PlasticLobes lobes;
  lobes.diffuse = s.albedo.cast<float>().array();
  lobes.specularTint = render::RGB::Ones();
  lobes.distribution = render::GgxDistribution(float(s.alphaU), float(s.alphaV));
  // A coat with no reflectance would have eta = 1: keep a hair above so the Fresnel term stays defined.
  lobes.eta = std::max(1.0001f, etaFromF0(s.specular));
  return lobes;
}

}  // namespace dome::eval
