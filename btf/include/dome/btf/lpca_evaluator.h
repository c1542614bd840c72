// Evaluating an LPCA-compressed BTF directly, without decoding it first: the
// renderer's BTF decode. A value is mean + basis . coefficients of the
// texel's cluster, blended over the 3 x 3 (view, light) samples of the
// triangulated layouts and bilinearly over 4 texels, exactly as BtfEvaluator
// blends a raw BTF (level 0, no mip pyramid).
//
// Layout for speed: per cluster and (view, light) entry one contiguous block
// (per channel the C basis values padded to a multiple of 8, then the 3
// channel means; lpca_decode.h), and per texel its C coefficients. Because
// decoding is linear in the coefficients, the 4 bilinear texels of one
// cluster are combined first (q = sum of weight x c), the 9 direction blocks
// next (A = sum of weight x block), and the value is A (share, q): about
// 12 (C + 1) multiply-adds per distinct cluster, no allocation.
//
// The decode is bound by memory (9 direction blocks per cluster anywhere in
// K x V x L blocks), so blocks are stored as half floats (C <= 8: 32 values,
// one 64-byte line), every block address of a query is known before the
// first block is read (no load waits on another, so the CPU overlaps the
// misses; there is no software prefetch), and the blend runs 16 wide
// (AVX-512) or 8 wide (AVX2 + F16C) when the CPU has them (runtime check;
// the portable loop gives the same values up to rounding order). Float
// storage is kept as an option (exact decode, twice the memory; portable
// loop). For C <= 8, half storage and the blended filters, evaluate()
// takes a one-pass AVX2 decode instead (lookups, grouping and blend in
// vector registers; src/lpca_decode_fused.h), equal to the general path up
// to rounding order.
//
// Texel filtering (TexelFilter):
//   Exact     every distinct cluster among the 4 bilinear texels is decoded
//             (up to 4 x 9 blocks): bilinear filtering of the decoded BTF.
//   Dominant  only the cluster holding the largest share W of the bilinear
//             weight is decoded (9 blocks), from its texels' coefficients
//             blended with their weights renormalised. Equal to Exact where
//             the 4 texels share a cluster (most lookups: clusters are
//             spatially coherent) and at texel centres; elsewhere the
//             difference is (1 - W) times (the dominant texels' weighted mean
//             minus the others'), so at most (1 - W) times the range of the
//             4 texels' values (tested).
//   Stochastic one texel, drawn with probability equal to its bilinear
//             weight from a uniform number u (9 blocks): its expectation
//             over u is Exact (stochastic texture filtering, Pharr et al.
//             2024; the renderer's estimate is linear in the value, so it
//             stays unbiased, with a little added variance).
// Direction filtering (DirectionFilter):
//   Interpolate  the 3 x 3 (view, light) samples blended barycentrically.
//   Stochastic   one view sample and one light sample, each drawn with
//                probability equal to its weight (the rest of u): one block
//                per cluster instead of 9; its expectation is Interpolate.
// The draws reuse u (the remainder of one draw is uniform for the next), so
// Stochastic texels with Stochastic directions read one block in all.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_file.h"
#include "dome/btf/hemisphere.h"
#include "dome/btf/lpca.h"

#include <array>
#include <memory>
#include <vector>

namespace dome::btf {

namespace detail {
struct DecodeJob;  // lpca_decode.h
// The one-pass decode's view of an evaluator (lpca_decode_fused.h):
// pointers into its arrays (heap blocks: valid while it lives, moved or not).
struct FusedModel {
  const uint16_t* blocks = nullptr;  // [cluster][view][light] blocks of 32 halves (lpca_decode.h)
  const float* coeffs = nullptr;     // [texel][8], zero padded
  const int32_t* cluster = nullptr;  // [texel]
  size_t clusterValues = 0;          // halves per cluster
  uint32_t viewValues = 0;           // halves per view row: lights x 32
  int width = 0, height = 0;
  HemisphereTriangulation::LocationTables lightCells{}, viewCells{};
  uint64_t id = 0;                   // the owner's id: key of the per-thread view-lookup cache
};
}  // namespace detail

class LpcaEvaluator {
 public:
  // The renderer decodes at most this many components.
  static constexpr int kMaxComponents = 127;

  enum class Storage { Half, Float };
  enum class TexelFilter { Exact, Dominant, Stochastic };
  enum class DirectionFilter { Interpolate, Stochastic };
  struct Filter {
    TexelFilter texels = TexelFilter::Exact;
    DirectionFilter directions = DirectionFilter::Interpolate;
  };
  // Best: the fastest blend this CPU runs; Avx2: at most AVX2 (tests);
  // Portable: the plain loop (tests).
  enum class Kernel { Best, Avx2, Portable };
  LpcaEvaluator(const LpcaModel& model, const std::vector<int32_t>& assignment, const Eigen::MatrixXf& coefficients,
                int width, int height, const DirectionLayout& lights, const DirectionLayout& views,
                Storage storage = Storage::Half, Kernel kernel = Kernel::Best);
  // From an "lpca" CompressedBtf (InputError for another codec or bad arrays).
  explicit LpcaEvaluator(const CompressedBtf& lpca, Storage storage = Storage::Half, Kernel kernel = Kernel::Best);

  // uv in [0, 1]^2 (clamped), directions in the local frame.
  Eigen::Vector3f evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light, const Eigen::Vector3f& view,
                           TexelFilter filter = TexelFilter::Exact) const {
    return evaluate(uv, light, view, Filter{filter, DirectionFilter::Interpolate}, 0.5f);
  }
  // u: uniform in [0, 1), used by the stochastic filters only.
  Eigen::Vector3f evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light, const Eigen::Vector3f& view,
                           Filter filter, float u) const;
  // Two light directions at one uv and view (a path vertex's light sample
  // and material sample): each value what evaluate() returns for it, bit
  // for bit, in less time than two calls on the one-pass decode (its two
  // block reads overlap; fusedDecodePair).
  std::array<Eigen::Vector3f, 2> evaluatePair(const Eigen::Vector2f& uv, const Eigen::Vector3f& light0,
                                              const Eigen::Vector3f& light1, const Eigen::Vector3f& view,
                                              Filter filter, float u) const;
  Eigen::Vector3f evaluateTexel(size_t texel, const Eigen::Vector3f& light, const Eigen::Vector3f& view) const;
  // The stored value of one sample entry (no interpolation).
  Eigen::Vector3f entry(size_t texel, size_t view, size_t light) const;

  int width() const { return width_; }
  int height() const { return height_; }
  int clusters() const { return clusters_; }
  int components() const { return components_; }
  int32_t cluster(size_t texel) const { return cluster_[texel]; }
  // The texel whose area holds uv (for per-texel sampling decisions).
  size_t texelAt(const Eigen::Vector2f& uv) const;
  const HemisphereTriangulation& lightTriangulation() const { return lights_; }
  const HemisphereTriangulation& viewTriangulation() const { return views_; }
  // Cluster means as K x D rows (what the sampling tables are built from).
  const Eigen::MatrixXf& means() const { return means_; }
  size_t memoryBytes() const;
  // The blended lookup in use: "fused-avx2" (the one-pass decode of
  // lpca_decode_fused.h: C <= 8, half storage, AVX2), else the blend
  // kernel's "avx512", "avx2" or "portable".
  const char* kernelName() const { return kernelName_; }

 private:
  void build(const LpcaModel& model, const std::vector<int32_t>& assignment, const Eigen::MatrixXf& coefficients,
             Kernel kernel);
  HemisphereTriangulation::ScaledWeights viewWeights(const Eigen::Vector3f& view) const;
  // evaluate() with TexelFilter::Stochastic.
  Eigen::Vector3f evaluateDrawnTexel(const Eigen::Vector2f& uv, const Eigen::Vector3f& light,
                                     const Eigen::Vector3f& view, DirectionFilter directions, float u) const;
  // The 9 (view, light) block offsets within a cluster and their weights.
  void directionBlocks(const DirectionWeights& l, const DirectionWeights& v, size_t* rel, float* weight) const;

  int width_ = 0, height_ = 0, clusters_ = 0, components_ = 0;
  size_t lightCount_ = 0, viewCount_ = 0;
  size_t padded_ = 0;  // C rounded up to 8: the coefficient row and each channel's basis segment
  size_t stride_ = 0;  // values per block: 3 padded_ + 3 means, rounded up to 16
  size_t clusterValues_ = 0;  // values per cluster: V L stride_
  Storage storage_ = Storage::Half;
  uint64_t id_ = 0;  // unique per evaluator (the view-lookup cache's key)
  HemisphereTriangulation lights_, views_;  // views_ shares lights_' tables when the layouts are equal
  struct Aligned {
    void operator()(void* p) const;
  };
  // [cluster][view][light][block], 64-byte aligned; over 2 MB: 2 MB aligned
  // and advised as huge pages (a lookup reads 9 random blocks of a model of
  // many MB: with 4 kB pages each would miss the TLB).
  std::unique_ptr<unsigned char[], Aligned> blocks_;
  void (*kernel_)(const detail::DecodeJob&, float*) = nullptr;
  bool fused_ = false;  // evaluate() takes the one-pass decode for the blended filters
  detail::FusedModel fusedModel_;
  void (*single_)(const void*, const float*, float, size_t, float*) = nullptr;  // one block of one texel
  const char* kernelName_ = "portable";
  std::vector<float> coeffs_;  // [texel][padded_], zero padded
  std::vector<int32_t> cluster_;
  Eigen::MatrixXf means_;
};

}  // namespace dome::btf
