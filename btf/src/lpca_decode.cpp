#include "lpca_decode.h"

#include "dome/btf/half_float.h"
#include "dome/datasets/cpu_features.h"

#include <algorithm>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define DOME_BTF_X86_KERNELS 1
#endif

namespace dome::btf::detail {

namespace {

// Per channel the basis segment's sum plus the mean slot.
void reduce(const float* total, size_t padded, float out[3]) {
  for (int ch = 0; ch < 3; ++ch) {
    float s = total[3 * padded + size_t(ch)];
    for (size_t k = 0; k < padded; ++k) s += total[size_t(ch) * padded + k];
    out[ch] = s;
  }
}

template <typename T>
float load(const T* p, size_t i) {
  if constexpr (sizeof(T) == 2)
    return halfToFloat(p[i]);
  else
    return p[i];
}

// Q_g into q (stride floats).
void fillQ(const DecodeJob& j, int g, float* q) {
  std::fill(q, q + j.stride, 0.f);
  for (int k = 0; k < 4; ++k) {
    const float t = j.member[g][k];
    for (size_t i = 0; i < j.padded; ++i) q[i] += t * j.rows[k][i];
  }
  for (int ch = 1; ch < 3; ++ch) std::copy(q, q + j.padded, q + size_t(ch) * j.padded);
  for (int ch = 0; ch < 3; ++ch) q[3 * j.padded + size_t(ch)] = j.share[g];
}

template <typename T>
void decodePortable(const DecodeJob& j, float out[3]) {
  const T* blocks = static_cast<const T*>(j.blocks);
  float total[512], a[512], q[512];  // stride <= 3 * 128 + 8 rounded to 16
  std::fill(total, total + j.stride, 0.f);
  for (int g = 0; g < j.groups; ++g) {
    fillQ(j, g, q);
    std::fill(a, a + j.stride, 0.f);
    for (int e = 0; e < j.entries; ++e) {
      const T* b = blocks + j.base[g] + j.rel[e];
      for (size_t k = 0; k < j.stride; ++k) a[k] += j.weight[e] * load(b, k);
    }
    for (size_t k = 0; k < j.stride; ++k) total[k] += a[k] * q[k];
  }
  reduce(total, j.padded, out);
}

template <typename T>
void decodeSinglePortable(const void* block, const float* row, float weight, size_t padded, float out[3]) {
  const T* b = static_cast<const T*>(block);
  for (int ch = 0; ch < 3; ++ch) {
    float s = load(b, 3 * padded + size_t(ch));
    for (size_t k = 0; k < padded; ++k) s += load(b, size_t(ch) * padded + k) * row[k];
    out[ch] = weight * s;
  }
}

#ifdef DOME_BTF_X86_KERNELS
// GCC 12 warns about the self-initialised "undefined" vectors inside its own
// AVX-512 intrinsics (a known false positive).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// (s0, s1, s2) = horizontal sums of c0, c1, c2, plus the first 3 lanes of m.
__attribute__((target("avx2,fma"))) inline void reduce3(__m256 c0, __m256 c1, __m256 c2, __m256 m, float out[3]) {
  const __m256 h = _mm256_hadd_ps(_mm256_hadd_ps(c0, c1), _mm256_hadd_ps(c2, _mm256_setzero_ps()));
  const __m128 s = _mm_add_ps(_mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps(h, 1)), _mm256_castps256_ps128(m));
  alignas(16) float r[4];
  _mm_store_ps(r, s);
  out[0] = r[0], out[1] = r[1], out[2] = r[2];
}

// q_g for P = 8: one vector.
__attribute__((target("avx2,fma"))) inline __m256 blendRows8(const DecodeJob& j, int g) {
  __m256 q = _mm256_mul_ps(_mm256_set1_ps(j.member[g][0]), _mm256_loadu_ps(j.rows[0]));
  for (int k = 1; k < 4; ++k) q = _mm256_fmadd_ps(_mm256_set1_ps(j.member[g][k]), _mm256_loadu_ps(j.rows[k]), q);
  return q;
}

// C <= 8 (stride 32), halves: 4 vectors of 8 per block.
__attribute__((target("avx2,fma,f16c"))) void decodeHalf32Avx2(const DecodeJob& j, float out[3]) {
  const uint16_t* blocks = static_cast<const uint16_t*>(j.blocks);
  __m256 t[4] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
  for (int g = 0; g < j.groups; ++g) {
    const uint16_t* b = blocks + j.base[g];
    __m256 a[4];
    if (j.entries == 1) {
      const __m256 w = _mm256_set1_ps(j.weight[0]);
      for (int c = 0; c < 4; ++c)
        a[c] = _mm256_mul_ps(w, _mm256_cvtph_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(b + j.rel[0] + 8 * c))));
    }
    // Three partial sums (one per view sample) keep the FMA chains short.
    for (int c = 0; c < 4 && j.entries != 1; ++c) {
      __m256 part[3];
      for (int i = 0; i < 3; ++i) {
        __m256 acc = _mm256_setzero_ps();
        for (int k = 0; k < 3; ++k) {
          const int e = 3 * i + k;
          const __m256 v = _mm256_cvtph_ps(_mm_load_si128(reinterpret_cast<const __m128i*>(b + j.rel[e] + 8 * c)));
          acc = _mm256_fmadd_ps(_mm256_set1_ps(j.weight[e]), v, acc);
        }
        part[i] = acc;
      }
      a[c] = _mm256_add_ps(_mm256_add_ps(part[0], part[1]), part[2]);
    }
    const __m256 q = blendRows8(j, g);
    const __m256 s = _mm256_blend_ps(_mm256_setzero_ps(), _mm256_set1_ps(j.share[g]), 0x07);
    for (int c = 0; c < 3; ++c) t[c] = _mm256_fmadd_ps(a[c], q, t[c]);
    t[3] = _mm256_fmadd_ps(a[3], s, t[3]);
  }
  reduce3(t[0], t[1], t[2], t[3], out);
}

// Any stride (multiple of 16), halves, 8 wide.
__attribute__((target("avx2,fma,f16c"))) void decodeHalfAvx2(const DecodeJob& j, float out[3]) {
  const uint16_t* blocks = static_cast<const uint16_t*>(j.blocks);
  alignas(32) float total[512], q[512];
  std::fill(total, total + j.stride, 0.f);
  for (int g = 0; g < j.groups; ++g) {
    fillQ(j, g, q);
    const uint16_t* b = blocks + j.base[g];
    for (size_t c = 0; c < j.stride; c += 8) {
      __m256 acc = _mm256_setzero_ps();
      for (int e = 0; e < j.entries; ++e)
        acc = _mm256_fmadd_ps(_mm256_set1_ps(j.weight[e]),
                              _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b + j.rel[e] + c))), acc);
      _mm256_store_ps(total + c, _mm256_fmadd_ps(acc, _mm256_load_ps(q + c), _mm256_load_ps(total + c)));
    }
  }
  reduce(total, j.padded, out);
}

// C <= 8 (stride 32), halves: 2 vectors of 16 per block.
__attribute__((target("avx512f,avx2,fma,f16c"))) void decodeHalf32Avx512(const DecodeJob& j, float out[3]) {
  const uint16_t* blocks = static_cast<const uint16_t*>(j.blocks);
  __m512 t0 = _mm512_setzero_ps(), t1 = _mm512_setzero_ps();
  for (int g = 0; g < j.groups; ++g) {
    const uint16_t* b = blocks + j.base[g];
    __m512 a0[3], a1[3];
    if (j.entries == 1) {
      const uint16_t* p = b + j.rel[0];
      const __m512 w = _mm512_set1_ps(j.weight[0]);
      a0[0] = _mm512_mul_ps(w, _mm512_cvtph_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(p))));
      a1[0] = _mm512_mul_ps(w, _mm512_cvtph_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(p + 16))));
      a0[1] = a0[2] = a1[1] = a1[2] = _mm512_setzero_ps();
    }
    for (int i = 0; i < 3 && j.entries != 1; ++i) {
      __m512 x0 = _mm512_setzero_ps(), x1 = _mm512_setzero_ps();
      for (int k = 0; k < 3; ++k) {
        const int e = 3 * i + k;
        const uint16_t* p = b + j.rel[e];
        const __m512 w = _mm512_set1_ps(j.weight[e]);
        x0 = _mm512_fmadd_ps(w, _mm512_cvtph_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(p))), x0);
        x1 = _mm512_fmadd_ps(w, _mm512_cvtph_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(p + 16))), x1);
      }
      a0[i] = x0, a1[i] = x1;
    }
    // Q = [q | q], [q | s s s 0 0 0 0 0].
    const __m256 q = blendRows8(j, g);
    const __m256 s = _mm256_blend_ps(_mm256_setzero_ps(), _mm256_set1_ps(j.share[g]), 0x07);
    const __m512d qq = _mm512_broadcast_f64x4(_mm256_castps_pd(q));
    const __m512 q0 = _mm512_castpd_ps(qq), q1 = _mm512_castpd_ps(_mm512_insertf64x4(qq, _mm256_castps_pd(s), 1));
    t0 = _mm512_fmadd_ps(_mm512_add_ps(_mm512_add_ps(a0[0], a0[1]), a0[2]), q0, t0);
    t1 = _mm512_fmadd_ps(_mm512_add_ps(_mm512_add_ps(a1[0], a1[1]), a1[2]), q1, t1);
  }
  const __m256 c0 = _mm512_castps512_ps256(t0), c1 = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(t0), 1));
  const __m256 c2 = _mm512_castps512_ps256(t1), m = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(t1), 1));
  reduce3(c0, c1, c2, m, out);
}

// Any stride (multiple of 16), halves, 16 wide.
__attribute__((target("avx512f,avx2,fma,f16c"))) void decodeHalfAvx512(const DecodeJob& j, float out[3]) {
  const uint16_t* blocks = static_cast<const uint16_t*>(j.blocks);
  alignas(64) float total[512], q[512];
  std::fill(total, total + j.stride, 0.f);
  for (int g = 0; g < j.groups; ++g) {
    fillQ(j, g, q);
    const uint16_t* b = blocks + j.base[g];
    for (size_t c = 0; c < j.stride; c += 16) {
      __m512 acc = _mm512_setzero_ps();
      for (int e = 0; e < j.entries; ++e)
        acc = _mm512_fmadd_ps(_mm512_set1_ps(j.weight[e]),
                              _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + j.rel[e] + c))), acc);
      _mm512_store_ps(total + c, _mm512_fmadd_ps(acc, _mm512_load_ps(q + c), _mm512_load_ps(total + c)));
    }
  }
  reduce(total, j.padded, out);
}

// One block, C <= 8 (stride 32), halves: [b_r | b_g] and [b_b | means]
// times [q | q] and [q | 1 1 1 0 ...], summed per 8 lanes.
__attribute__((target("avx2,fma,f16c"))) void decodeSingleHalf32Avx2(const void* block, const float* row, float weight,
                                                                     size_t, float out[3]) {
  const __m128i* b = static_cast<const __m128i*>(block);
  const __m256 q = _mm256_loadu_ps(row), ones = _mm256_setr_ps(1, 1, 1, 0, 0, 0, 0, 0);
  reduce3(_mm256_mul_ps(_mm256_cvtph_ps(_mm_load_si128(b)), q), _mm256_mul_ps(_mm256_cvtph_ps(_mm_load_si128(b + 1)), q),
          _mm256_mul_ps(_mm256_cvtph_ps(_mm_load_si128(b + 2)), q),
          _mm256_mul_ps(_mm256_cvtph_ps(_mm_load_si128(b + 3)), ones), out);
  out[0] *= weight, out[1] *= weight, out[2] *= weight;
}

__attribute__((target("avx512f,avx2,fma,f16c"))) void decodeSingleHalf32Avx512(const void* block, const float* row,
                                                                             float weight, size_t, float out[3]) {
  const __m256i* b = static_cast<const __m256i*>(block);
  const __m256 q = _mm256_loadu_ps(row), ones = _mm256_setr_ps(1, 1, 1, 0, 0, 0, 0, 0);
  const __m512d qq = _mm512_broadcast_f64x4(_mm256_castps_pd(q));
  const __m512 q0 = _mm512_castpd_ps(qq), q1 = _mm512_castpd_ps(_mm512_insertf64x4(qq, _mm256_castps_pd(ones), 1));
  const __m512 t0 = _mm512_mul_ps(_mm512_cvtph_ps(_mm256_load_si256(b)), q0);
  const __m512 t1 = _mm512_mul_ps(_mm512_cvtph_ps(_mm256_load_si256(b + 1)), q1);
  const __m256 c0 = _mm512_castps512_ps256(t0), c1 = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(t0), 1));
  const __m256 c2 = _mm512_castps512_ps256(t1), m = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(t1), 1));
  reduce3(c0, c1, c2, m, out);
  out[0] *= weight, out[1] *= weight, out[2] *= weight;
}

#pragma GCC diagnostic pop

bool haveAvx2() {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && dome::cpuHasF16c();
}
bool haveAvx512() { return haveAvx2() && __builtin_cpu_supports("avx512f"); }
#endif

}  // namespace

SingleDecodeKernel portableSingleDecodeKernel(bool half) {
  return half ? decodeSinglePortable<uint16_t> : decodeSinglePortable<float>;
}

SingleDecodeKernel selectSingleDecodeKernel(bool half, size_t stride, bool allowAvx512) {
#ifdef DOME_BTF_X86_KERNELS
  if (half && stride == 32 && allowAvx512 && haveAvx512()) return decodeSingleHalf32Avx512;
  if (half && stride == 32 && haveAvx2()) return decodeSingleHalf32Avx2;
#endif
  (void)stride, (void)allowAvx512;
  return portableSingleDecodeKernel(half);
}

DecodeKernel portableDecodeKernel(bool half) { return half ? decodePortable<uint16_t> : decodePortable<float>; }

DecodeKernel selectDecodeKernel(bool half, size_t stride, bool allowAvx512, const char** name) {
#ifdef DOME_BTF_X86_KERNELS
  if (half && allowAvx512 && haveAvx512()) {
    *name = "avx512";
    return stride == 32 ? decodeHalf32Avx512 : decodeHalfAvx512;
  }
  if (half && haveAvx2()) {
    *name = "avx2";
    return stride == 32 ? decodeHalf32Avx2 : decodeHalfAvx2;
  }
#endif
  (void)stride, (void)allowAvx512;
  *name = "portable";
  return portableDecodeKernel(half);
}

}  // namespace dome::btf::detail
