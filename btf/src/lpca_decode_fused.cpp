#include "lpca_decode_fused.h"

#include "lpca_decode.h"
#include "dome/datasets/cpu_features.h"

#include <algorithm>
#include <cmath>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define DOME_BTF_FUSED_KERNEL 1
#endif

namespace dome::btf::detail {

#ifdef DOME_BTF_FUSED_KERNEL

bool fusedDecodeSupported() {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && dome::cpuHasF16c();
}

namespace {

// A direction lookup: weights and layout indices in lanes 0-2 (lane 3 is 0
// in weight, unspecified in index), and the common factor of the weights.
struct FusedLookup {
  __m128 weight;
  __m128i index;
  float scale;
};

// HemisphereTriangulation::lookup<Light>, the common case in registers: the
// direction's cell, its first face, the cone coordinates as three column
// multiply-adds. Whenever lookup() would go further (the first face does
// not hold the direction, no weight is left above the horizon, a degenerate
// direction) it is called itself.
template <bool Light>
DOME_BTF_FUSED_TARGET inline FusedLookup fusedLookup(const HemisphereTriangulation& tri,
                                                 const HemisphereTriangulation::LocationTables& t, float x, float y,
                                                 float zIn) {
  constexpr int kGrid = HemisphereTriangulation::kGrid;
  const float z = detail::maxZero(zIn);
  const float length = std::abs(x) + std::abs(y) + z;
  if (__builtin_expect(length > 0 && length < 1e30f, 1)) {
    const float r = 1 / length, half = 0.5f * kGrid;
    const int gx = int(detail::clampTo(((x + y) * r + 1) * half, 0.0f, kGrid - 0.5f));
    const int gy = int(detail::clampTo(((x - y) * r + 1) * half, 0.0f, kGrid - 0.5f));
    const uint32_t entry = t.cell[size_t(gy * kGrid + gx)];
    const HemisphereTriangulation::FaceRecord* f = &t.faces[entry & 0x7fff];
    // Columns 0 and 1 load with the next column's first entry in lane 3,
    // column 2 rotated from m[5..8] so that its lane 3 is m[5], not the
    // index bits after it (a denormal as a float: slow to multiply).
    const __m128 column2 = _mm_shuffle_ps(_mm_loadu_ps(f->m + 5), _mm_loadu_ps(f->m + 5), _MM_SHUFFLE(0, 3, 2, 1));
    const __m128 c = _mm_fmadd_ps(column2, _mm_set1_ps(z),
                                  _mm_fmadd_ps(_mm_loadu_ps(f->m + 3), _mm_set1_ps(y),
                                               _mm_mul_ps(_mm_loadu_ps(f->m), _mm_set1_ps(x))));
    const bool holds =
        (entry & 0x8000) || (_mm_movemask_ps(_mm_cmpge_ps(c, _mm_set1_ps(-1e-6f * length))) & 7) == 7;
    if (__builtin_expect(holds, 1)) {
      const __m128i index = _mm_loadu_si128(reinterpret_cast<const __m128i*>(f->index));
      // The closure vertex (index -1) has weight 0; lane 3 is not a slot.
      const __m128i closure = _mm_or_si128(_mm_srai_epi32(index, 31), _mm_setr_epi32(0, 0, 0, -1));
      __m128 w = _mm_andnot_ps(_mm_castsi128_ps(closure), _mm_max_ps(c, _mm_setzero_ps()));
      const float sum =
          (_mm_cvtss_f32(w) + _mm_cvtss_f32(_mm_shuffle_ps(w, w, 1))) + _mm_cvtss_f32(_mm_movehl_ps(w, w));
      if (__builtin_expect(sum > 0, 1)) {
        if (Light) {
          // Each weight times cos(theta) s where s > 0 (lookup()).
          const float cosTheta = z / std::sqrt(x * x + y * y + z * z);
          const __m128 s = _mm_loadu_ps(f->scale);
          w = _mm_mul_ps(w, _mm_blendv_ps(_mm_set1_ps(1.0f), _mm_mul_ps(_mm_set1_ps(cosTheta), s),
                                          _mm_cmpgt_ps(s, _mm_setzero_ps())));
        }
        return {w, _mm_andnot_si128(closure, index), 1 / sum};
      }
    }
  }
  const HemisphereTriangulation::ScaledWeights s = tri.lookup<Light>(Eigen::Vector3f(x, y, zIn));
  const DirectionWeights& d = s.weights;
  return {_mm_setr_ps(d.weight[0], d.weight[1], d.weight[2], 0),
          _mm_setr_epi32(d.index[0], d.index[1], d.index[2], 0), s.scale};
}

// The view lookup, reused for the bit-identical direction of this thread's
// last call on the same model (a path tracer evaluates one wo with several
// wi in a row), as LpcaEvaluator does on its general path.
DOME_BTF_FUSED_TARGET inline FusedLookup fusedViewLookup(const FusedModel& m, const HemisphereTriangulation& views,
                                                     const float view[3]) {
  struct Last {
    uint64_t owner = 0;
    float x = 0, y = 0, z = 0;
    FusedLookup lookup;
  };
  thread_local Last last;
  if (last.owner == m.id && last.x == view[0] && last.y == view[1] && last.z == view[2]) return last.lookup;
  const FusedLookup l = fusedLookup<false>(views, m.viewCells, view[0], view[1], view[2]);
  last.owner = m.id, last.x = view[0], last.y = view[1], last.z = view[2], last.lookup = l;
  return l;
}

// 8 halves at p (16-byte aligned) as floats.
DOME_BTF_FUSED_TARGET inline __m256 halves8(const uint16_t* p) {
  return _mm256_cvtph_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(p)));
}

// The decode of N light directions at one uv and view: the view lookup,
// the texels' groups and each group's coefficients are shared, and the N
// lights' block reads are issued together (the CPU overlaps their latency,
// which one query at a time leaves exposed). Per light the arithmetic is
// that of N = 1, in the same order: bit-identical values.
template <int N>
DOME_BTF_FUSED_TARGET inline void fusedDecodeN(const FusedModel& m, const HemisphereTriangulation& lights,
                                               const HemisphereTriangulation& views, const float uv[2],
                                               const float* light, const float view[3], bool dominant, float* out) {
  FusedLookup ls[N];
  for (int k = 0; k < N; ++k)
    ls[k] = fusedLookup<true>(lights, m.lightCells, light[3 * k], light[3 * k + 1], light[3 * k + 2]);
  const FusedLookup v = fusedViewLookup(m, views, view);
  const BilinearTexels bt = bilinearTexels(uv[0], uv[1], m.width, m.height);
  const size_t* texel = bt.texel;
  const float tx = bt.tx, ty = bt.ty;
  const int32_t cl[4] = {m.cluster[texel[0]], m.cluster[texel[1]], m.cluster[texel[2]], m.cluster[texel[3]]};
  const __m128 weight = _mm_mul_ps(_mm_setr_ps(1 - tx, tx, 1 - tx, tx), _mm_setr_ps(1 - ty, 1 - ty, ty, ty));
  const __m128i clusters = _mm_setr_epi32(cl[0], cl[1], cl[2], cl[3]);

  // Groups (lpca_decode.h): texel k leads one when its weight is not 0 and
  // no earlier texel of non-zero weight has its cluster.
  const unsigned nonZero = unsigned(_mm_movemask_ps(_mm_cmpneq_ps(weight, _mm_setzero_ps())));
  auto sameCluster = [&](int k) { return _mm_castsi128_ps(_mm_cmpeq_epi32(clusters, _mm_set1_epi32(cl[k]))); };
  unsigned lead = 0;
  for (int k = 0; k < 4; ++k) {
    const unsigned earlier = unsigned(_mm_movemask_ps(sameCluster(k))) & nonZero & ((1u << k) - 1);
    lead |= ((nonZero >> k) & 1u & unsigned(earlier == 0)) << k;
  }
  // A group's texel weights t_gk and share s_g (summed in texel order, as
  // the general path).
  alignas(16) float member[4][4];
  float share[4];
  for (unsigned rest = lead; rest; rest &= rest - 1) {
    const int g = __builtin_ctz(rest);
    _mm_store_ps(member[g], _mm_and_ps(weight, sameCluster(g)));
    share[g] = ((member[g][0] + member[g][1]) + member[g][2]) + member[g][3];
  }
  if (dominant) {
    // Only the group of the largest share (the first on ties), renormalised.
    int best = __builtin_ctz(lead);
    for (unsigned rest = lead & (lead - 1); rest; rest &= rest - 1) {
      const int g = __builtin_ctz(rest);
      if (share[g] > share[best]) best = g;
    }
    for (int k = 0; k < 4; ++k) member[best][k] /= share[best];
    share[best] = 1, lead = 1u << best;
  }

  // Block offsets (halves) within a cluster: view row + light sample.
  alignas(16) int32_t viewOffset[4], lightOffset[N][4];
  alignas(16) float viewWeight[4], lightWeight[N][4];
  _mm_store_si128(reinterpret_cast<__m128i*>(viewOffset),
                  _mm_mullo_epi32(v.index, _mm_set1_epi32(int32_t(m.viewValues))));
  _mm_store_ps(viewWeight, v.weight);
  for (int k = 0; k < N; ++k) {
    _mm_store_si128(reinterpret_cast<__m128i*>(lightOffset[k]), _mm_slli_epi32(ls[k].index, 5));
    _mm_store_ps(lightWeight[k], ls[k].weight);
  }

  __m256 t[N][4];
  for (int k = 0; k < N; ++k)
    for (int c = 0; c < 4; ++c) t[k][c] = _mm256_setzero_ps();
  for (unsigned rest = lead; rest; rest &= rest - 1) {
    const int g = __builtin_ctz(rest);
    const uint16_t* b = m.blocks + size_t(cl[g]) * m.clusterValues;
    const uint16_t* row[3] = {b + viewOffset[0], b + viewOffset[1], b + viewOffset[2]};
    // q_g, and the share in the 3 mean slots.
    __m256 q = _mm256_mul_ps(_mm256_broadcast_ss(&member[g][0]), _mm256_loadu_ps(m.coeffs + texel[0] * 8));
    for (int k = 1; k < 4; ++k)
      q = _mm256_fmadd_ps(_mm256_broadcast_ss(&member[g][k]), _mm256_loadu_ps(m.coeffs + texel[k] * 8), q);
    const __m256 s = _mm256_blend_ps(_mm256_setzero_ps(), _mm256_set1_ps(share[g]), 0x07);
    for (int k = 0; k < N; ++k) {
      __m256 a[4];
      for (int c = 0; c < 4; ++c) {
        // Per view sample the light blend, then the view blend.
        __m256 acc = _mm256_setzero_ps();
        for (int i = 0; i < 3; ++i) {
          const uint16_t* r = row[i] + 8 * c;
          __m256 x = _mm256_mul_ps(_mm256_broadcast_ss(&lightWeight[k][0]), halves8(r + lightOffset[k][0]));
          x = _mm256_fmadd_ps(_mm256_broadcast_ss(&lightWeight[k][1]), halves8(r + lightOffset[k][1]), x);
          x = _mm256_fmadd_ps(_mm256_broadcast_ss(&lightWeight[k][2]), halves8(r + lightOffset[k][2]), x);
          acc = _mm256_fmadd_ps(_mm256_broadcast_ss(&viewWeight[i]), x, acc);
        }
        a[c] = acc;
      }
      for (int c = 0; c < 3; ++c) t[k][c] = _mm256_fmadd_ps(a[c], q, t[k][c]);
      t[k][3] = _mm256_fmadd_ps(a[3], s, t[k][3]);
    }
  }
  for (int k = 0; k < N; ++k) {
    // Per channel the sum of its basis segment plus its mean slot.
    const __m256 h = _mm256_hadd_ps(_mm256_hadd_ps(t[k][0], t[k][1]), _mm256_hadd_ps(t[k][2], _mm256_setzero_ps()));
    const __m128 sum = _mm_add_ps(_mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps(h, 1)),
                                  _mm256_castps256_ps128(t[k][3]));
    const __m128 value = _mm_mul_ps(sum, _mm_set1_ps(ls[k].scale * v.scale));
    alignas(16) float r[4];
    _mm_store_ps(r, value);
    out[3 * k] = r[0], out[3 * k + 1] = r[1], out[3 * k + 2] = r[2];
  }
}

}  // namespace

DOME_BTF_FUSED_TARGET void fusedDecode(const FusedModel& m, const HemisphereTriangulation& lights,
                                   const HemisphereTriangulation& views, const float uv[2], const float light[3],
                                   const float view[3], bool dominant, float out[3]) {
  fusedDecodeN<1>(m, lights, views, uv, light, view, dominant, out);
}

DOME_BTF_FUSED_TARGET void fusedDecodePair(const FusedModel& m, const HemisphereTriangulation& lights,
                                           const HemisphereTriangulation& views, const float uv[2],
                                           const float light[6], const float view[3], bool dominant, float out[6]) {
  fusedDecodeN<2>(m, lights, views, uv, light, view, dominant, out);
}

#else

bool fusedDecodeSupported() { return false; }
void fusedDecode(const FusedModel&, const HemisphereTriangulation&, const HemisphereTriangulation&, const float*,
                 const float*, const float*, bool, float out[3]) {
  out[0] = out[1] = out[2] = 0;  // never called: fusedDecodeSupported() is false
}
void fusedDecodePair(const FusedModel&, const HemisphereTriangulation&, const HemisphereTriangulation&, const float*,
                     const float*, const float*, bool, float out[6]) {
  for (int i = 0; i < 6; ++i) out[i] = 0;  // never called: fusedDecodeSupported() is false
}

#endif

}  // namespace dome::btf::detail
