#include "dome/btf/lpca_evaluator.h"

#include "dome/btf/codec.h"
#include "dome/datasets/error.h"
#include "lpca_decode.h"
#include "lpca_decode_fused.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace dome::btf {

namespace {
// The view triangulation shares the light triangulation's tables when both
// layouts are the same direction set (the usual square BTF): one copy in the
// caches instead of two.
HemisphereTriangulation viewTriangulationFor(const HemisphereTriangulation& lights, const DirectionLayout& lightLayout,
                                             const DirectionLayout& views) {
  if (views.directions == lightLayout.directions) return lights;
  return HemisphereTriangulation(views.directions);
}
}  // namespace

LpcaEvaluator::LpcaEvaluator(const LpcaModel& model, const std::vector<int32_t>& assignment,
                             const Eigen::MatrixXf& coefficients, int width, int height, const DirectionLayout& lights,
                             const DirectionLayout& views, Storage storage, Kernel kernel)
    : width_(width), height_(height), lightCount_(lights.size()), viewCount_(views.size()), storage_(storage),
      lights_(lights.directions), views_(viewTriangulationFor(lights_, lights, views)) {
  build(model, assignment, coefficients, kernel);
}

LpcaEvaluator::LpcaEvaluator(const CompressedBtf& lpca, Storage storage, Kernel kernel)
    : width_(lpca.width), height_(lpca.height), lightCount_(lpca.lights.size()), viewCount_(lpca.views.size()),
      storage_(storage), lights_(lpca.lights.directions), views_(viewTriangulationFor(lights_, lpca.lights, lpca.views)) {
  LpcaCompressed l = lpcaFromCompressed(lpca);
  build(l.model, l.assignment, l.coefficients, kernel);
}

void LpcaEvaluator::build(const LpcaModel& model, const std::vector<int32_t>& assignment,
                          const Eigen::MatrixXf& coefficients, Kernel kernel) {
  clusters_ = model.clusters();
  components_ = model.components();
  size_t n = size_t(width_) * size_t(height_), entries = lightCount_ * viewCount_;
  if (size_t(model.dimension()) != 3 * entries) throw InputError("LPCA model dimension does not match the layouts");
  if (assignment.size() != n || size_t(coefficients.rows()) != n || coefficients.cols() != components_)
    throw InputError("LPCA assignment or coefficients do not match the atlas");
  if (components_ > kMaxComponents)
    throw InputError("LPCA with " + std::to_string(components_) + " components: the renderer decodes at most " +
                     std::to_string(kMaxComponents));
  padded_ = (size_t(std::max(components_, 1)) + 7) / 8 * 8;
  stride_ = (3 * padded_ + 3 + 15) / 16 * 16;
  clusterValues_ = entries * stride_;
  const size_t total = size_t(clusters_) * clusterValues_;
  std::vector<float> packed(total, 0.f);
  for (int k = 0; k < clusters_; ++k) {
    const Eigen::MatrixXf& basis = model.bases[size_t(k)];  // D x C
    for (size_t e = 0; e < entries; ++e) {
      float* dst = &packed[size_t(k) * clusterValues_ + e * stride_];
      for (int ch = 0; ch < 3; ++ch) {
        Eigen::Index d = Eigen::Index(3 * e) + ch;
        dst[3 * padded_ + size_t(ch)] = model.means(k, d);
        for (int c = 0; c < components_; ++c) dst[size_t(ch) * padded_ + size_t(c)] = basis(d, c);
      }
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
  } else {
    std::copy(packed.begin(), packed.end(), static_cast<float*>(memory));
  }
  const bool half = storage_ == Storage::Half;
  if (kernel == Kernel::Portable) {
    kernel_ = detail::portableDecodeKernel(half);
    single_ = detail::portableSingleDecodeKernel(half);
    kernelName_ = "portable";
  } else {
    kernel_ = detail::selectDecodeKernel(half, stride_, kernel == Kernel::Best, &kernelName_);
    single_ = detail::selectSingleDecodeKernel(half, stride_, kernel == Kernel::Best);
  }
  static std::atomic<uint64_t> nextId{1};
  id_ = nextId++;
  coeffs_.assign(n * padded_, 0.f);
  cluster_.resize(n);
  for (size_t t = 0; t < n; ++t) {
    if (assignment[t] < 0 || assignment[t] >= clusters_) throw InputError("LPCA cluster id out of range");
    cluster_[t] = assignment[t];
    for (int c = 0; c < components_; ++c) coeffs_[t * padded_ + size_t(c)] = coefficients(Eigen::Index(t), c);
  }
  means_ = model.means;
  // The one-pass decode: half blocks of 32 values, offsets within a cluster in 32 bits.
  if (storage_ == Storage::Half && stride_ == 32 && kernel != Kernel::Portable && clusterValues_ < (size_t(1) << 31) &&
      detail::fusedDecodeSupported()) {
    // (No AVX-512 variant: with its blend 16 wide it measured slower.)
    fused_ = true;
    kernelName_ = "fused-avx2";
    fusedModel_.blocks = static_cast<const uint16_t*>(memory);
    fusedModel_.coeffs = coeffs_.data();
    fusedModel_.cluster = cluster_.data();
    fusedModel_.clusterValues = clusterValues_;
    fusedModel_.viewValues = uint32_t(lightCount_ * stride_);
    fusedModel_.width = width_, fusedModel_.height = height_;
    fusedModel_.lightCells = lights_.locationTables(), fusedModel_.viewCells = views_.locationTables();
    fusedModel_.id = id_;
  }
}

size_t LpcaEvaluator::memoryBytes() const {
  size_t blocks = size_t(clusters_) * clusterValues_;
  return (storage_ == Storage::Half ? blocks * sizeof(uint16_t) : blocks * sizeof(float)) +
         (coeffs_.size() + size_t(means_.size())) * sizeof(float) + cluster_.size() * sizeof(int32_t);
}

void LpcaEvaluator::Aligned::operator()(void* p) const { std::free(p); }

void LpcaEvaluator::directionBlocks(const DirectionWeights& l, const DirectionWeights& v, size_t* rel,
                                    float* weight) const {
  // Always 9 blocks, zero weights included: no branch on the weights (a
  // zero-weight index is still a valid sample).
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      rel[3 * i + j] = (size_t(v.index[size_t(i)]) * lightCount_ + size_t(l.index[size_t(j)])) * stride_;
      weight[3 * i + j] = v.weight[size_t(i)] * l.weight[size_t(j)];
    }
}

HemisphereTriangulation::ScaledWeights LpcaEvaluator::viewWeights(const Eigen::Vector3f& view) const {
  // A renderer evaluates one shading point's wo with several wi in a row
  // (light sample, material sample): the last view lookup of this thread is
  // kept and reused for the bit-identical direction (exact, per evaluator).
  struct Last {
    uint64_t owner = 0;  // an evaluator's id (not its address, which a later one may reuse)
    Eigen::Vector3f view;
    HemisphereTriangulation::ScaledWeights weights;
  };
  thread_local Last last;
  if (last.owner == id_ && last.view == view) return last.weights;
  const HemisphereTriangulation::ScaledWeights w = views_.lookup<false>(view);
  last.owner = id_, last.view = view, last.weights = w;
  return w;
}

size_t LpcaEvaluator::texelAt(const Eigen::Vector2f& uv) const {
  int x = std::clamp(int(std::clamp(uv.x(), 0.f, 1.f) * float(width_)), 0, width_ - 1);
  int y = std::clamp(int(std::clamp(uv.y(), 0.f, 1.f) * float(height_)), 0, height_ - 1);
  return size_t(y) * size_t(width_) + size_t(x);
}

namespace {

// Index k of the cumulative weights in which u (uniform in [0, 1)) falls
// (probability weight[k] / sum), and with Remap u rescaled to [0, 1) within
// that weight: the next draw's number. Branch-free but for the rare
// zero-weight pick (u on a boundary), which takes the largest weight.
template <bool Remap, int N>
[[gnu::always_inline]] inline int drawByWeight(const float (&weight)[N], float& u) {
  float cumulative[N];
  float c = 0;
  for (int i = 0; i < N; ++i) {
    cumulative[i] = c;
    c += weight[i];
  }
  const float x = u * c;
  int k = 0;
  for (int i = 1; i < N; ++i) k += int(x >= cumulative[i]);
  if (__builtin_expect(!(weight[k] > 0), 0)) {
    k = 0;
    for (int i = 1; i < N; ++i)
      if (weight[i] > weight[k]) k = i;
    u = 0.5f;
    return k;
  }
  if (Remap) u = std::clamp((x - cumulative[k]) / weight[k], 0.0f, 0x1.fffffep-1f);
  return k;
}

// Of two neighbours a and b, b with probability t; u rescaled as above.
[[gnu::always_inline]] inline int drawOfTwo(int a, int b, float t, float& u) {
  const bool second = u >= 1 - t;
  u = std::clamp(second ? (u - (1 - t)) / t : u / (1 - t), 0.0f, 0x1.fffffep-1f);
  return second ? b : a;
}

}  // namespace

std::array<Eigen::Vector3f, 2> LpcaEvaluator::evaluatePair(const Eigen::Vector2f& uv, const Eigen::Vector3f& light0,
                                                           const Eigen::Vector3f& light1, const Eigen::Vector3f& view,
                                                           Filter filter, float u) const {
  if (fused_ && filter.texels != TexelFilter::Stochastic && filter.directions == DirectionFilter::Interpolate) {
    const float light[6] = {light0.x(), light0.y(), light0.z(), light1.x(), light1.y(), light1.z()};
    float o[6];
    detail::fusedDecodePair(fusedModel_, lights_, views_, uv.data(), light, view.data(),
                            filter.texels == TexelFilter::Dominant, o);
    return {Eigen::Vector3f(o[0], o[1], o[2]), Eigen::Vector3f(o[3], o[4], o[5])};
  }
  return {evaluate(uv, light0, view, filter, u), evaluate(uv, light1, view, filter, u)};
}

Eigen::Vector3f LpcaEvaluator::evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light,
                                        const Eigen::Vector3f& view, Filter filter, float u) const {
  if (filter.texels == TexelFilter::Stochastic) return evaluateDrawnTexel(uv, light, view, filter.directions, u);
  if (fused_ && filter.directions == DirectionFilter::Interpolate) {
    float out[3];
    detail::fusedDecode(fusedModel_, lights_, views_, uv.data(), light.data(), view.data(),
                        filter.texels == TexelFilter::Dominant, out);
    return {out[0], out[1], out[2]};
  }
  // Written without data-dependent branches where it can be (random queries
  // would mispredict them): the two direction lookups, the texel weights and
  // the grouping of texels by cluster are independent chains the CPU
  // overlaps, and the one loop left runs over the groups (kernel_).
  // Both unnormalised: their common factors scale the result at the end.
  const HemisphereTriangulation::ScaledWeights l = lights_.lookup<true>(light), v = viewWeights(view);
  const detail::BilinearTexels bt = detail::bilinearTexels(uv.x(), uv.y(), width_, height_);
  const size_t* texel = bt.texel;
  const float tx = bt.tx, ty = bt.ty;
  u = std::clamp(u, 0.0f, 0x1.fffffep-1f);
  size_t rel[9];
  float w9[9];
  directionBlocks(l.weights, v.weights, rel, w9);
  int entries = 9;
  if (filter.directions == DirectionFilter::Stochastic) {
    // One (view, light) pair with probability w_v w_l / (sum w_v sum w_l),
    // weighted by the sums: the blend's expectation.
    const float wv[3] = {v.weights.weight[0], v.weights.weight[1], v.weights.weight[2]};
    const float wl[3] = {l.weights.weight[0], l.weights.weight[1], l.weights.weight[2]};
    const int i = drawByWeight<true>(wv, u), j = drawByWeight<false>(wl, u);
    rel[0] = rel[3 * i + j];
    w9[0] = (wv[0] + wv[1] + wv[2]) * (wl[0] + wl[1] + wl[2]);
    entries = 1;
  }
  int groups = 0;
  int leader[4] = {0, 0, 0, 0};
  float member[4][4], share[4];
  size_t base[4];
  const float* rows[4];
  {
    const float weight[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
    int cl[4];
    for (int k = 0; k < 4; ++k) cl[k] = cluster_[texel[k]], rows[k] = &coeffs_[texel[k] * padded_];
    // Groups: one per distinct cluster among the texels of non-zero weight,
    // led by its first such texel (stored unconditionally, counted if a leader).
    for (int k = 0; k < 4; ++k) {
      bool repeat = false;
      for (int j = 0; j < k; ++j) repeat |= (weight[j] != 0) & (cl[j] == cl[k]);
      leader[groups] = k;
      groups += int((weight[k] != 0) & !repeat);
    }
    for (int g = 0; g < 4; ++g) {
      const int c = cl[leader[g]];
      share[g] = 0;
      for (int k = 0; k < 4; ++k) {
        member[g][k] = cl[k] == c ? weight[k] : 0.0f;
        share[g] += member[g][k];
      }
      base[g] = size_t(c) * clusterValues_;
    }
    if (filter.texels == TexelFilter::Dominant && groups > 1) {
      // Only the group of the largest share, its texels' weights renormalised.
      int best = 0;
      for (int g = 1; g < groups; ++g)
        if (share[g] > share[best]) best = g;
      for (int k = 0; k < 4; ++k) member[0][k] = member[best][k] / share[best];
      base[0] = base[best], share[0] = 1, groups = 1;
    }
  }
  detail::DecodeJob job{blocks_.get(), stride_, padded_, rel, w9, entries, groups, base, rows, member, share};
  float out[3];
  kernel_(job, out);
  const float scale = l.scale * v.scale;
  return {out[0] * scale, out[1] * scale, out[2] * scale};
}

Eigen::Vector3f LpcaEvaluator::evaluateDrawnTexel(const Eigen::Vector2f& uv, const Eigen::Vector3f& light,
                                                  const Eigen::Vector3f& view, DirectionFilter directions,
                                                  float u) const {
  const HemisphereTriangulation::ScaledWeights l = lights_.lookup<true>(light), v = viewWeights(view);
  // The texel first: it needs only uv, so its draws overlap the lookups. The
  // bilinear weights factor, so the column and the row are drawn apart.
  const float fx = std::clamp(uv.x(), 0.f, 1.f) * float(width_) - 0.5f;
  const float fy = std::clamp(uv.y(), 0.f, 1.f) * float(height_) - 0.5f;
  const float flx = std::floor(fx), fly = std::floor(fy);
  const int x0 = int(flx), y0 = int(fly);
  u = std::clamp(u, 0.0f, 0x1.fffffep-1f);
  const int x = drawOfTwo(std::max(x0, 0), std::min(x0 + 1, width_ - 1), fx - flx, u);
  const int y = drawOfTwo(std::max(y0, 0), std::min(y0 + 1, height_ - 1), fy - fly, u);
  const size_t texel = size_t(std::clamp(y, 0, height_ - 1)) * size_t(width_) + size_t(std::clamp(x, 0, width_ - 1));
  const float* row = &coeffs_[texel * padded_];
  const size_t base = size_t(cluster_[texel]) * clusterValues_;
  const float scale = l.scale * v.scale;
  float out[3];
  if (directions == DirectionFilter::Stochastic) {
    const float wv[3] = {v.weights.weight[0], v.weights.weight[1], v.weights.weight[2]};
    const float wl[3] = {l.weights.weight[0], l.weights.weight[1], l.weights.weight[2]};
    const int i = drawByWeight<true>(wv, u), j = drawByWeight<false>(wl, u);
    const size_t offset =
        base + (size_t(v.weights.index[size_t(i)]) * lightCount_ + size_t(l.weights.index[size_t(j)])) * stride_;
    const size_t bytes = storage_ == Storage::Half ? sizeof(uint16_t) : sizeof(float);
    single_(blocks_.get() + offset * bytes, row, (wv[0] + wv[1] + wv[2]) * (wl[0] + wl[1] + wl[2]) * scale, padded_, out);
    return {out[0], out[1], out[2]};
  }
  size_t rel[9];
  float w9[9];
  directionBlocks(l.weights, v.weights, rel, w9);
  const float* rows[4] = {row, row, row, row};
  const float member[1][4] = {{1, 0, 0, 0}}, share[1] = {1};
  detail::DecodeJob job{blocks_.get(), stride_, padded_, rel, w9, 9, 1, &base, rows, member, share};
  kernel_(job, out);
  return {out[0] * scale, out[1] * scale, out[2] * scale};
}

Eigen::Vector3f LpcaEvaluator::evaluateTexel(size_t texel, const Eigen::Vector3f& light, const Eigen::Vector3f& view) const {
  size_t rel[9], base[1] = {size_t(cluster_[texel]) * clusterValues_};
  float w9[9];
  directionBlocks(lights_.lightWeights(light), views_.weights(view), rel, w9);
  const float* row = &coeffs_[texel * padded_];
  const float* rows[4] = {row, row, row, row};
  const float member[1][4] = {{1, 0, 0, 0}}, share[1] = {1};
  detail::DecodeJob job{blocks_.get(), stride_, padded_, rel, w9, 9, 1, base, rows, member, share};
  float out[3];
  kernel_(job, out);
  return {out[0], out[1], out[2]};
}

Eigen::Vector3f LpcaEvaluator::entry(size_t texel, size_t view, size_t light) const {
  const size_t offset = size_t(cluster_[texel]) * clusterValues_ + (view * lightCount_ + light) * stride_;
  const float* q = &coeffs_[texel * padded_];
  auto value = [&](size_t i) {
    return storage_ == Storage::Half ? halfToFloat(reinterpret_cast<const uint16_t*>(blocks_.get())[offset + i])
                                     : reinterpret_cast<const float*>(blocks_.get())[offset + i];
  };
  Eigen::Vector3f out;
  for (int ch = 0; ch < 3; ++ch) {
    float s = value(3 * padded_ + size_t(ch));
    for (int k = 0; k < components_; ++k) s += value(size_t(ch) * padded_ + size_t(k)) * q[k];
    out[ch] = s;
  }
  return out;
}

}  // namespace dome::btf
