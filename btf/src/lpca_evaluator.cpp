#include "dome/btf/lpca_evaluator.h"

#include "dome/btf/codec.h"
#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>

namespace dome::btf {

LpcaEvaluator::LpcaEvaluator(const LpcaModel& model, const std::vector<int32_t>& assignment,
                             const Eigen::MatrixXf& coefficients, int width, int height, const DirectionLayout& lights,
                             const DirectionLayout& views)
    : width_(width), height_(height), lightCount_(lights.size()), viewCount_(views.size()),
      lights_(lights.directions), views_(views.directions) {
  build(model, assignment, coefficients);
}

LpcaEvaluator::LpcaEvaluator(const CompressedBtf& lpca)
    : width_(lpca.width), height_(lpca.height), lightCount_(lpca.lights.size()), viewCount_(lpca.views.size()),
      lights_(lpca.lights.directions), views_(lpca.views.directions) {
  LpcaCompressed l = lpcaFromCompressed(lpca);
  build(l.model, l.assignment, l.coefficients);
}

void LpcaEvaluator::build(const LpcaModel& model, const std::vector<int32_t>& assignment,
                          const Eigen::MatrixXf& coefficients) {
  clusters_ = model.clusters();
  components_ = model.components();
  size_t n = size_t(width_) * size_t(height_), entries = lightCount_ * viewCount_;
  if (size_t(model.dimension()) != 3 * entries) throw InputError("LPCA model dimension does not match the layouts");
  if (assignment.size() != n || size_t(coefficients.rows()) != n || coefficients.cols() != components_)
    throw InputError("LPCA assignment or coefficients do not match the atlas");
  if (components_ > kMaxComponents)
    throw InputError("LPCA with " + std::to_string(components_) + " components: the renderer decodes at most " +
                     std::to_string(kMaxComponents));
  const size_t c1 = size_t(components_) + 1;
  block_ = 3 * c1;
  packed_.resize(size_t(clusters_) * entries * block_);
  for (int k = 0; k < clusters_; ++k) {
    const Eigen::MatrixXf& basis = model.bases[size_t(k)];  // D x C
    for (size_t e = 0; e < entries; ++e)
      for (int ch = 0; ch < 3; ++ch) {
        Eigen::Index d = Eigen::Index(3 * e) + ch;
        float* dst = &packed_[(size_t(k) * entries + e) * block_ + size_t(ch) * c1];
        dst[0] = model.means(k, d);
        for (int c = 0; c < components_; ++c) dst[1 + c] = basis(d, c);
      }
  }
  coeffs_.assign(n * c1, 0.f);
  cluster_.resize(n);
  for (size_t t = 0; t < n; ++t) {
    if (assignment[t] < 0 || assignment[t] >= clusters_) throw InputError("LPCA cluster id out of range");
    cluster_[t] = assignment[t];
    coeffs_[t * c1] = 1.f;
    for (int c = 0; c < components_; ++c) coeffs_[t * c1 + 1 + size_t(c)] = coefficients(Eigen::Index(t), c);
  }
  means_ = model.means;
}

size_t LpcaEvaluator::memoryBytes() const {
  return (packed_.size() + coeffs_.size() + size_t(means_.size())) * sizeof(float) + cluster_.size() * sizeof(int32_t);
}

void LpcaEvaluator::accumulate(int cluster, const float* q, const DirectionWeights& l, const DirectionWeights& v,
                               float* out) const {
  const size_t c1 = size_t(components_) + 1, entries = lightCount_ * viewCount_;
  const float* base = &packed_[size_t(cluster) * entries * block_];
  float a[3 * (kMaxComponents + 1)];
  std::fill(a, a + block_, 0.f);
  for (int i = 0; i < 3; ++i) {
    float wv = v.weight[size_t(i)];
    if (wv == 0) continue;
    const float* row = base + size_t(v.index[size_t(i)]) * lightCount_ * block_;
    for (int j = 0; j < 3; ++j) {
      float w = wv * l.weight[size_t(j)];
      if (w == 0) continue;
      const float* b = row + size_t(l.index[size_t(j)]) * block_;
      for (size_t k = 0; k < block_; ++k) a[k] += w * b[k];
    }
  }
  for (int ch = 0; ch < 3; ++ch) {
    const float* ac = a + size_t(ch) * c1;
    float s = 0;
    for (size_t k = 0; k < c1; ++k) s += ac[k] * q[k];
    out[ch] += s;
  }
}

size_t LpcaEvaluator::texelAt(const Eigen::Vector2f& uv) const {
  int x = std::clamp(int(std::clamp(uv.x(), 0.f, 1.f) * float(width_)), 0, width_ - 1);
  int y = std::clamp(int(std::clamp(uv.y(), 0.f, 1.f) * float(height_)), 0, height_ - 1);
  return size_t(y) * size_t(width_) + size_t(x);
}

Eigen::Vector3f LpcaEvaluator::evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light,
                                        const Eigen::Vector3f& view) const {
  DirectionWeights l = lights_.weights(light), v = views_.weights(view);
  // Bilinear texel weights as BtfEvaluator (texel centres at (x + 0.5) / W).
  float fx = std::clamp(uv.x(), 0.f, 1.f) * float(width_) - 0.5f, fy = std::clamp(uv.y(), 0.f, 1.f) * float(height_) - 0.5f;
  int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  float tx = fx - float(x0), ty = fy - float(y0);
  size_t texel[4];
  float weight[4];
  for (int k = 0; k < 4; ++k) {
    int dx = k & 1, dy = k >> 1;
    int x = std::clamp(x0 + dx, 0, width_ - 1), y = std::clamp(y0 + dy, 0, height_ - 1);
    texel[k] = size_t(y) * size_t(width_) + size_t(x);
    weight[k] = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
  }
  const size_t c1 = size_t(components_) + 1;
  float out[3] = {0, 0, 0};
  bool done[4] = {false, false, false, false};
  float q[kMaxComponents + 1];
  for (int k = 0; k < 4; ++k) {
    if (done[k] || weight[k] == 0) continue;
    int c = cluster_[texel[k]];
    // Texels of one cluster share the model: blend their coefficients first.
    std::fill(q, q + c1, 0.f);
    for (int m = k; m < 4; ++m) {
      if (done[m] || weight[m] == 0 || cluster_[texel[m]] != c) continue;
      const float* src = &coeffs_[texel[m] * c1];
      for (size_t i = 0; i < c1; ++i) q[i] += weight[m] * src[i];
      done[m] = true;
    }
    accumulate(c, q, l, v, out);
  }
  return {out[0], out[1], out[2]};
}

Eigen::Vector3f LpcaEvaluator::evaluateTexel(size_t texel, const Eigen::Vector3f& light, const Eigen::Vector3f& view) const {
  float out[3] = {0, 0, 0};
  accumulate(cluster_[texel], &coeffs_[texel * (size_t(components_) + 1)], lights_.weights(light), views_.weights(view), out);
  return {out[0], out[1], out[2]};
}

Eigen::Vector3f LpcaEvaluator::entry(size_t texel, size_t view, size_t light) const {
  const size_t c1 = size_t(components_) + 1;
  const float* b = &packed_[((size_t(cluster_[texel]) * viewCount_ + view) * lightCount_ + light) * block_];
  const float* q = &coeffs_[texel * c1];
  Eigen::Vector3f out;
  for (int ch = 0; ch < 3; ++ch) {
    float s = 0;
    for (size_t k = 0; k < c1; ++k) s += b[size_t(ch) * c1 + k] * q[k];
    out[ch] = s;
  }
  return out;
}

}  // namespace dome::btf
