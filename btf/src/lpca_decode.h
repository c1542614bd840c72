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
#include <cstddef>
#include <cstdint>

namespace dome::btf::detail {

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
