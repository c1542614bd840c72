// The inner loop of LpcaEvaluator (internal to the library): per group g of
// the bilinear texels that share a cluster, q_g = sum_k t_gk c_k blends the
// texels' coefficient rows (t_gk the texel's weight when it is in the group,
// else 0), the 9 (view, light) blocks of the cluster are blended with their
// weights, A_g = sum_e w_e B_{g,e}, multiplied entry by entry with
// Q_g = (q_g, q_g, q_g, s_g) and summed over the groups; per channel the
// value is then the sum of that channel's basis segment plus its mean slot.
//
// Block layout (stride values, a multiple of 16): per channel the C basis
// values padded to P (a multiple of 8), then the 3 channel means, then zeros:
//   [b_r(P)] [b_g(P)] [b_b(P)] [m_r m_g m_b 0 ...]
// Q_g has the same layout: q_g three times (rows are zero padded) and the
// group's share s_g of the bilinear weight in the 3 mean slots.
// C <= 8: P = 8, 32 values, one 64-byte line as half floats.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace dome::btf::detail {

// The 4 bilinear texels of uv (clamped to [0, 1]^2; texel centres at
// (x + 0.5) / W as BtfEvaluator, clamped at the border), in the order
// (x0, y0), (x1, y0), (x0, y1), (x1, y1), and the fractions (tx, ty) their
// weights are made of.
struct BilinearTexels {
  size_t texel[4];
  float tx, ty;
};
inline BilinearTexels bilinearTexels(float u, float v, int width, int height) {
  const float fx = std::clamp(u, 0.f, 1.f) * float(width) - 0.5f;
  const float fy = std::clamp(v, 0.f, 1.f) * float(height) - 0.5f;
  const float flx = std::floor(fx), fly = std::floor(fy);
  const int x0 = int(flx), y0 = int(fly);
  const int xa = std::clamp(x0, 0, width - 1), xb = std::clamp(x0 + 1, 0, width - 1);
  const int ya = std::clamp(y0, 0, height - 1), yb = std::clamp(y0 + 1, 0, height - 1);
  const size_t w = size_t(width);
  return {{size_t(ya) * w + size_t(xa), size_t(ya) * w + size_t(xb), size_t(yb) * w + size_t(xa),
           size_t(yb) * w + size_t(xb)},
          fx - flx,
          fy - fly};
}

struct DecodeJob {
  const void* blocks;         // uint16_t halves or floats, 64-byte aligned
  size_t stride, padded;      // values per block, P
  const size_t* rel;          // `entries` block offsets (values) within a cluster
  const float* weight;        // their weights
  int entries;                // 9 (interpolated directions) or 1 (one drawn sample)
  int groups;                 // 1 to 4
  const size_t* base;         // per group: offset (values) of its cluster's first block
  const float* const* rows;   // the 4 texels' coefficient rows (P floats)
  const float (*member)[4];   // per group: t_gk
  const float* share;         // per group: s_g
};

using DecodeKernel = void (*)(const DecodeJob&, float out[3]);
// One block of one texel (the stochastic filters' lookup): out = weight x
// (basis . row + mean) per channel; block: stride values, row: P floats.
using SingleDecodeKernel = void (*)(const void* block, const float* row, float weight, size_t padded, float out[3]);

// The best kernel for the storage and this CPU (runtime check): AVX-512
// (unless allowAvx512 is false), AVX2 + FMA + F16C, or the portable loop
// (float storage always portable); name says which ("avx512", "avx2",
// "portable").
DecodeKernel selectDecodeKernel(bool half, size_t stride, bool allowAvx512, const char** name);
// The same for one block (no groups, no direction blend).
SingleDecodeKernel selectSingleDecodeKernel(bool half, size_t stride, bool allowAvx512);
// The portable loop alone (tests compare the SIMD kernels against it).
DecodeKernel portableDecodeKernel(bool half);
SingleDecodeKernel portableSingleDecodeKernel(bool half);

}  // namespace dome::btf::detail
