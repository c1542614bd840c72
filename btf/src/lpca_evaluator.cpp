#include "dome/btf/lpca_evaluator.h"

#include "dome/btf/codec.h"
#include "dome/datasets/error.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#ifdef __linux__
#include <sys/mman.h>
#endif

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace dome::btf {

namespace {

bool haveSimd() {
#if defined(__x86_64__) && defined(__GNUC__)
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("f16c");
#else
  return false;
#endif
}

// a[0, stride) = sum_e weight[e] * blocks[offset[e] .. + stride), halves to floats.
void blendHalf(const uint16_t* blocks, const size_t* offset, const float* weight, int count, size_t stride, float* a) {
  std::fill(a, a + stride, 0.f);
  for (int e = 0; e < count; ++e)
    for (size_t k = 0; k < stride; ++k) a[k] += weight[e] * halfToFloat(blocks[offset[e] + k]);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma,f16c"))) void blendHalfSimd(const uint16_t* blocks, const size_t* offset,
                                                             const float* weight, int count, size_t stride, float* a) {
  for (size_t k = 0; k < stride; k += 8) {
    __m256 acc = _mm256_setzero_ps();
    for (int e = 0; e < count; ++e) {
      __m256 v = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(blocks + offset[e] + k)));
      acc = _mm256_fmadd_ps(_mm256_set1_ps(weight[e]), v, acc);
    }
    _mm256_storeu_ps(a + k, acc);
  }
}
#else
void blendHalfSimd(const uint16_t* blocks, const size_t* offset, const float* weight, int count, size_t stride, float* a) {
  blendHalf(blocks, offset, weight, count, stride, a);
}
#endif

}  // namespace

LpcaEvaluator::LpcaEvaluator(const LpcaModel& model, const std::vector<int32_t>& assignment,
                             const Eigen::MatrixXf& coefficients, int width, int height, const DirectionLayout& lights,
                             const DirectionLayout& views, Storage storage)
    : width_(width), height_(height), lightCount_(lights.size()), viewCount_(views.size()), storage_(storage),
      lights_(lights.directions), views_(views.directions) {
  build(model, assignment, coefficients);
}

LpcaEvaluator::LpcaEvaluator(const CompressedBtf& lpca, Storage storage)
    : width_(lpca.width), height_(lpca.height), lightCount_(lpca.lights.size()), viewCount_(lpca.views.size()),
      storage_(storage), lights_(lpca.lights.directions), views_(lpca.views.directions) {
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
  stride_ = (block_ + 7) / 8 * 8;
  const size_t total = size_t(clusters_) * entries * stride_;
  std::vector<float> packed(total, 0.f);
  for (int k = 0; k < clusters_; ++k) {
    const Eigen::MatrixXf& basis = model.bases[size_t(k)];  // D x C
    for (size_t e = 0; e < entries; ++e)
      for (int ch = 0; ch < 3; ++ch) {
        Eigen::Index d = Eigen::Index(3 * e) + ch;
        float* dst = &packed[(size_t(k) * entries + e) * stride_ + size_t(ch) * c1];
        dst[0] = model.means(k, d);
        for (int c = 0; c < components_; ++c) dst[1 + c] = basis(d, c);
      }
  }
  const size_t valueBytes = storage_ == Storage::Half ? sizeof(uint16_t) : sizeof(float), huge = size_t(2) << 20;
  const size_t bytes = std::max<size_t>(64, total * valueBytes), align = bytes >= huge ? huge : 64;
  const size_t allocated = (bytes + align - 1) / align * align;
  void* memory = std::aligned_alloc(align, allocated);
  if (!memory) throw std::bad_alloc();
#ifdef __linux__
  if (align == huge) madvise(memory, allocated, MADV_HUGEPAGE);  // advice only: ignore failure
#endif
  blocks_.reset(static_cast<unsigned char*>(memory));
  if (storage_ == Storage::Half) {
    uint16_t* h = static_cast<uint16_t*>(memory);
    for (size_t i = 0; i < total; ++i) h[i] = floatToHalf(packed[i]);
    half_ = h;
  } else {
    float* f = static_cast<float*>(memory);
    std::copy(packed.begin(), packed.end(), f);
    float_ = f;
  }
  simd_ = haveSimd();
  static std::atomic<uint64_t> nextId{1};
  id_ = nextId++;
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
  size_t blocks = size_t(clusters_) * lightCount_ * viewCount_ * stride_;
  return (storage_ == Storage::Half ? blocks * sizeof(uint16_t) : blocks * sizeof(float)) +
         (coeffs_.size() + size_t(means_.size())) * sizeof(float) + cluster_.size() * sizeof(int32_t);
}

void LpcaEvaluator::Aligned::operator()(void* p) const { std::free(p); }

int LpcaEvaluator::blocks(int cluster, const DirectionWeights& l, const DirectionWeights& v, size_t* offset,
                          float* weight) const {
  const size_t base = size_t(cluster) * viewCount_ * lightCount_;
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    float wv = v.weight[size_t(i)];
    if (wv == 0) continue;
    for (int j = 0; j < 3; ++j) {
      float w = wv * l.weight[size_t(j)];
      if (w == 0) continue;
      offset[count] = (base + size_t(v.index[size_t(i)]) * lightCount_ + size_t(l.index[size_t(j)])) * stride_;
      weight[count++] = w;
    }
  }
  return count;
}

void LpcaEvaluator::accumulate(const size_t* offset, const float* weight, int count, const float* q, float* out) const {
  alignas(32) float a[3 * (kMaxComponents + 1) + 8];
  if (storage_ == Storage::Half) {
    if (simd_)
      blendHalfSimd(half_, offset, weight, count, stride_, a);
    else
      blendHalf(half_, offset, weight, count, stride_, a);
  } else {
    std::fill(a, a + stride_, 0.f);
    for (int e = 0; e < count; ++e) {
      const float* b = &float_[offset[e]];
      for (size_t k = 0; k < stride_; ++k) a[k] += weight[e] * b[k];
    }
  }
  const size_t c1 = size_t(components_) + 1;
  for (int ch = 0; ch < 3; ++ch) {
    const float* ac = a + size_t(ch) * c1;
    float s = 0;
    for (size_t k = 0; k < c1; ++k) s += ac[k] * q[k];
    out[ch] += s;
  }
}

DirectionWeights LpcaEvaluator::viewWeights(const Eigen::Vector3f& view) const {
  // A renderer evaluates one shading point's wo with several wi in a row
  // (light sample, material sample): the last view lookup of this thread is
  // kept and reused for the bit-identical direction (exact, per evaluator).
  struct Last {
    uint64_t owner = 0;  // an evaluator's id (not its address, which a later one may reuse)
    Eigen::Vector3f view;
    DirectionWeights weights;
  };
  thread_local Last last;
  if (last.owner == id_ && last.view == view) return last.weights;
  DirectionWeights w = views_.weights(view);
  last.owner = id_, last.view = view, last.weights = w;
  return w;
}

size_t LpcaEvaluator::texelAt(const Eigen::Vector2f& uv) const {
  int x = std::clamp(int(std::clamp(uv.x(), 0.f, 1.f) * float(width_)), 0, width_ - 1);
  int y = std::clamp(int(std::clamp(uv.y(), 0.f, 1.f) * float(height_)), 0, height_ - 1);
  return size_t(y) * size_t(width_) + size_t(x);
}

Eigen::Vector3f LpcaEvaluator::evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light,
                                        const Eigen::Vector3f& view, TexelFilter filter) const {
  // Bilinear texel weights as BtfEvaluator (texel centres at (x + 0.5) / W).
  float fx = std::clamp(uv.x(), 0.f, 1.f) * float(width_) - 0.5f, fy = std::clamp(uv.y(), 0.f, 1.f) * float(height_) - 0.5f;
  int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  float tx = fx - float(x0), ty = fy - float(y0);
  size_t texel[4];
  float weight[4];
  int clusterOf[4];
  for (int k = 0; k < 4; ++k) {
    int dx = k & 1, dy = k >> 1;
    int x = std::clamp(x0 + dx, 0, width_ - 1), y = std::clamp(y0 + dy, 0, height_ - 1);
    texel[k] = size_t(y) * size_t(width_) + size_t(x);
    weight[k] = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
    clusterOf[k] = cluster_[texel[k]];
  }
  // Clusters to decode, each with the texels (a bit mask) whose coefficients it blends.
  int chosen[4], members[4], distinct = 0;
  float share[4] = {0, 0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    if (weight[k] == 0) continue;
    int d = 0;
    while (d < distinct && chosen[d] != clusterOf[k]) ++d;
    if (d == distinct) chosen[distinct] = clusterOf[k], members[distinct] = 0, ++distinct;
    members[d] |= 1 << k;
    share[d] += weight[k];
  }
  float scale[4] = {1, 1, 1, 1};
  if (filter == TexelFilter::Dominant && distinct > 1) {
    int best = 0;
    for (int d = 1; d < distinct; ++d)
      if (share[d] > share[best]) best = d;
    chosen[0] = chosen[best], members[0] = members[best], scale[0] = 1 / share[best];
    distinct = 1;
  }
  DirectionWeights l = lights_.lightWeights(light), v = viewWeights(view);
  const size_t c1 = size_t(components_) + 1;
  float q[4][kMaxComponents + 1];
  size_t offset[4][9];
  float weightOf[4][9];
  int count[4];
  const char* base = storage_ == Storage::Half ? reinterpret_cast<const char*>(half_)
                                                : reinterpret_cast<const char*>(float_);
  const size_t valueBytes = storage_ == Storage::Half ? sizeof(uint16_t) : sizeof(float), blockBytes = stride_ * valueBytes;
  for (int d = 0; d < distinct; ++d) {
    count[d] = blocks(chosen[d], l, v, offset[d], weightOf[d]);
    // Every block's cache lines requested before any is used.
    for (int e = 0; e < count[d]; ++e)
      for (size_t k = 0; k < blockBytes; k += 64) __builtin_prefetch(base + offset[d][e] * valueBytes + k);
  }
  // Texels of one cluster share the model: blend their coefficients first.
  for (int d = 0; d < distinct; ++d) {
    float* qd = q[d];
    std::fill(qd, qd + c1, 0.f);
    for (int k = 0; k < 4; ++k) {
      if (!(members[d] >> k & 1)) continue;
      const float* src = &coeffs_[texel[k] * c1];
      const float w = weight[k] * scale[d];
      for (size_t i = 0; i < c1; ++i) qd[i] += w * src[i];
    }
  }
  float out[3] = {0, 0, 0};
  for (int d = 0; d < distinct; ++d) accumulate(offset[d], weightOf[d], count[d], q[d], out);
  return {out[0], out[1], out[2]};
}

Eigen::Vector3f LpcaEvaluator::evaluateTexel(size_t texel, const Eigen::Vector3f& light, const Eigen::Vector3f& view) const {
  size_t offset[9];
  float weight[9];
  int count = blocks(cluster_[texel], lights_.lightWeights(light), views_.weights(view), offset, weight);
  float out[3] = {0, 0, 0};
  accumulate(offset, weight, count, &coeffs_[texel * (size_t(components_) + 1)], out);
  return {out[0], out[1], out[2]};
}

Eigen::Vector3f LpcaEvaluator::entry(size_t texel, size_t view, size_t light) const {
  const size_t c1 = size_t(components_) + 1;
  size_t offset = ((size_t(cluster_[texel]) * viewCount_ + view) * lightCount_ + light) * stride_;
  const float* q = &coeffs_[texel * c1];
  Eigen::Vector3f out;
  for (int ch = 0; ch < 3; ++ch) {
    float s = 0;
    for (size_t k = 0; k < c1; ++k) {
      size_t i = offset + size_t(ch) * c1 + k;
      s += (storage_ == Storage::Half ? halfToFloat(half_[i]) : float_[i]) * q[k];
    }
    out[ch] = s;
  }
  return out;
}

}  // namespace dome::btf
