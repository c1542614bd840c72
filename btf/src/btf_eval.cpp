#include "dome/btf/btf_eval.h"

#include <algorithm>
#include <cmath>

namespace dome::btf {

BtfEvaluator::BtfEvaluator(const Btf& btf, bool buildMipmaps)
    : btf_(&btf), lights_(btf.lights.directions), views_(btf.views.directions) {
  if (!buildMipmaps) return;
  size_t d = btf.dimension();
  int w = btf.width, h = btf.height;
  const uint16_t* src = btf.values.data();
  while (w > 1 || h > 1) {
    Level level;
    level.width = std::max(1, (w + 1) / 2);
    level.height = std::max(1, (h + 1) / 2);
    level.values.resize(size_t(level.width) * size_t(level.height) * d);
    std::vector<float> sum(d);
    for (int y = 0; y < level.height; ++y)
      for (int x = 0; x < level.width; ++x) {
        std::fill(sum.begin(), sum.end(), 0.0f);
        int n = 0;
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            int sx = std::min(w - 1, 2 * x + dx), sy = std::min(h - 1, 2 * y + dy);
            const uint16_t* t = src + (size_t(sy) * size_t(w) + size_t(sx)) * d;
            for (size_t i = 0; i < d; ++i) sum[i] += halfToFloat(t[i]);
            ++n;
          }
        uint16_t* dst = &level.values[(size_t(y) * size_t(level.width) + size_t(x)) * d];
        for (size_t i = 0; i < d; ++i) dst[i] = floatToHalf(sum[i] / float(n));
      }
    levels_.push_back(std::move(level));
    w = levels_.back().width;
    h = levels_.back().height;
    src = levels_.back().values.data();
  }
}

Eigen::Vector3f BtfEvaluator::texelValue(const uint16_t* texel, const DirectionWeights& l, const DirectionWeights& v) const {
  Eigen::Vector3f out = Eigen::Vector3f::Zero();
  size_t nl = btf_->lightCount();
  for (int i = 0; i < 3; ++i) {
    if (v.weight[size_t(i)] == 0) continue;
    for (int j = 0; j < 3; ++j) {
      float w = v.weight[size_t(i)] * l.weight[size_t(j)];
      if (w == 0) continue;
      const uint16_t* e = texel + 3 * (size_t(v.index[size_t(i)]) * nl + size_t(l.index[size_t(j)]));
      out += w * Eigen::Vector3f(halfToFloat(e[0]), halfToFloat(e[1]), halfToFloat(e[2]));
    }
  }
  return out;
}

Eigen::Vector3f BtfEvaluator::bilinear(int level, const Eigen::Vector2f& uv, const DirectionWeights& l,
                                       const DirectionWeights& v) const {
  int w = level == 0 ? btf_->width : levels_[size_t(level - 1)].width;
  int h = level == 0 ? btf_->height : levels_[size_t(level - 1)].height;
  const uint16_t* values = level == 0 ? btf_->values.data() : levels_[size_t(level - 1)].values.data();
  size_t d = btf_->dimension();
  float fx = std::clamp(uv.x(), 0.0f, 1.0f) * float(w) - 0.5f, fy = std::clamp(uv.y(), 0.0f, 1.0f) * float(h) - 0.5f;
  int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  float tx = fx - float(x0), ty = fy - float(y0);
  Eigen::Vector3f out = Eigen::Vector3f::Zero();
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      float wgt = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
      if (wgt == 0) continue;
      int x = std::clamp(x0 + dx, 0, w - 1), y = std::clamp(y0 + dy, 0, h - 1);
      out += wgt * texelValue(values + (size_t(y) * size_t(w) + size_t(x)) * d, l, v);
    }
  return out;
}

Eigen::Vector3f BtfEvaluator::evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light, const Eigen::Vector3f& view,
                                       float footprint) const {
  DirectionWeights l = lights_.lightWeights(light), v = views_.weights(view);
  float texels = footprint * float(std::max(btf_->width, btf_->height));
  float level = texels > 1 ? std::log2(texels) : 0.0f;
  level = std::min(level, float(levelCount() - 1));
  int l0 = int(std::floor(level));
  float t = level - float(l0);
  Eigen::Vector3f out = bilinear(l0, uv, l, v);
  if (t > 0 && l0 + 1 < levelCount()) out = (1 - t) * out + t * bilinear(l0 + 1, uv, l, v);
  return out;
}

Eigen::Vector3f BtfEvaluator::evaluateTexel(size_t texel, const Eigen::Vector3f& light, const Eigen::Vector3f& view) const {
  return texelValue(btf_->values.data() + texel * btf_->dimension(), lights_.lightWeights(light), views_.weights(view));
}

}  // namespace dome::btf
