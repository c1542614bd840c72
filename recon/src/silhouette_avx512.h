// The AVX-512 kernels behind SilhouetteViews' batched tests (included by
// silhouette_views.cpp only): point verdicts 8 at a time (insideBatch,
// insideBlock) and boundRect for 8 boxes at a time (classifyCentersBatch).
// Each evaluates the scalar definition's IEEE operations in the same order
// (the library has no FP contraction), so the results are the scalar ones;
// where a faster estimate is used (a * (1 / z) for a / z), lanes it cannot
// settle exactly are redone with the scalar expression.
#pragma once
#include "dome/recon/silhouette_views.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define DOME_INSIDE_BATCH_AVX512 1
#include <immintrin.h>

#include <algorithm>
#include <cstdint>

namespace dome::recon::avx512 {

// GCC 12 warns about the vector arguments of these inline helpers (no ABI
// crosses a file here; reported at the end of the including file, so not popped) and
// about the intrinsics' own undefined-value idiom.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#define DOME_AVX512 __attribute__((target("avx512f,avx512vl,avx512dq")))
// ((p x + q y) + r z) + d, the order of ViewProjection::pixel.
DOME_AVX512 inline __m512d dot8(__m512d p, __m512d q, __m512d r, __m512d d, __m512d x, __m512d y, __m512d z) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(p, x), _mm512_mul_pd(q, y)), _mm512_mul_pd(r, z)), d);
}
// floor(clamp(q, -1e6, 1e6) + 0.5): ViewProjection::indexOfPixel (floor is
// exact however it is computed); a NaN stays NaN (max and min return their
// second operand when one is NaN).
DOME_AVX512 inline __m512d pixelIndex8(__m512d q, __m512d lo, __m512d hi, __m512d half) {
  const __m512d y = _mm512_add_pd(_mm512_min_pd(hi, _mm512_max_pd(lo, q)), half);
  return _mm512_roundscale_pd(y, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
}
// (|a0 - c p8| sx + |a1 - c p9| sy + |a2 - c p10| sz) rMin: boundRect's spread.
DOME_AVX512 inline __m512d spreadOf(__m512d c, __m512d a0, __m512d a1, __m512d a2, __m512d p8, __m512d p9,
                                    __m512d p10, __m512d sx, __m512d sy, __m512d sz, __m512d rMin) {
  const __m512d t0 = _mm512_mul_pd(_mm512_abs_pd(_mm512_sub_pd(a0, _mm512_mul_pd(c, p8))), sx);
  const __m512d t1 = _mm512_mul_pd(_mm512_abs_pd(_mm512_sub_pd(a1, _mm512_mul_pd(c, p9))), sy);
  const __m512d t2 = _mm512_mul_pd(_mm512_abs_pd(_mm512_sub_pd(a2, _mm512_mul_pd(c, p10))), sz);
  return _mm512_mul_pd(_mm512_add_pd(_mm512_add_pd(t0, t1), t2), rMin);
}
DOME_AVX512 inline void storeIndex8(int32_t* out, __m512d q, __m512d lo, __m512d hi, __m512d half) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), _mm512_cvttpd_epi32(pixelIndex8(q, lo, hi, half)));
}
// The verdicts of 8 points from inside()'s z, a and b (their bits), for the
// lanes in `asked`. The quotients q = a / z (and b / z) are first estimated
// as e = a * (1 / z) (one division for both): |e - q| <= 3 ulps of q, which
// is <= 3.5e-10 while |q| <= 1e6 (beyond, both clamp to the same bound).
// Clamping moves no two values further apart and the rounded + 0.5 adds at
// most an ulp of y (<= 1.2e-10) either way, so fl(clamp(q) + 0.5) lies
// within 1e-9 of y = fl(clamp(e) + 0.5): when y is farther than that from an
// integer, both have the same floor. Lanes where it is not (a centre within
// ~1e-9 px of a pixel edge; 1 / z not finite) are redone with the true
// divisions, so the pixel index is inside()'s in every case.
struct Verdicts8 {
  __m512d lo, hi, half, one, tolerance, below1, infinity;
  __m256i x0, y0, bw, bh, tilesX, seven;
  const uint64_t* bits;
  DOME_AVX512 explicit Verdicts8(const SilhouetteViews::MaskBits& m)
      : lo(_mm512_set1_pd(-1e6)), hi(_mm512_set1_pd(1e6)), half(_mm512_set1_pd(0.5)), one(_mm512_set1_pd(1.0)),
        tolerance(_mm512_set1_pd(1e-9)), below1(_mm512_set1_pd(1.0 - 1e-9)),
        infinity(_mm512_set1_pd(__builtin_inf())), x0(_mm256_set1_epi32(m.x0)), y0(_mm256_set1_epi32(m.y0)),
        bw(_mm256_set1_epi32(m.x1 - m.x0)), bh(_mm256_set1_epi32(m.y1 - m.y0)), tilesX(_mm256_set1_epi32(m.tilesX)),
        seven(_mm256_set1_epi32(7)), bits(m.bits) {}
  // The floor of fl(clamp(e) + 0.5), and whether it is sure to be that of the true quotient.
  DOME_AVX512 __m512d floorOf(__m512d e, __mmask8& sure) const {
    const __m512d y = _mm512_add_pd(_mm512_min_pd(hi, _mm512_max_pd(lo, e)), half);
    const __m512d f = _mm512_roundscale_pd(y, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512d frac = _mm512_sub_pd(y, f);
    sure &= _mm512_cmp_pd_mask(frac, tolerance, _CMP_GT_OQ) & _mm512_cmp_pd_mask(frac, below1, _CMP_LT_OQ);
    return f;
  }
  DOME_AVX512 __mmask8 operator()(__m512d z, __m512d a, __m512d b, __mmask8 asked) const {
    const __mmask8 front = _mm512_mask_cmp_pd_mask(asked, z, _mm512_setzero_pd(), _CMP_GT_OQ);
    if (!front) return 0;
    const __m512d r = _mm512_div_pd(one, z);
    __mmask8 sure = _mm512_cmp_pd_mask(r, infinity, _CMP_LT_OQ);
    __m512d fu = floorOf(_mm512_mul_pd(a, r), sure);
    __m512d fv = floorOf(_mm512_mul_pd(b, r), sure);
    if (const __mmask8 redo = front & ~sure) {
      fu = _mm512_mask_mov_pd(fu, redo, pixelIndex8(_mm512_maskz_div_pd(redo, a, z), lo, hi, half));
      fv = _mm512_mask_mov_pd(fv, redo, pixelIndex8(_mm512_maskz_div_pd(redo, b, z), lo, hi, half));
    }
    // Word and bit in the view's bit mask; pixels outside its bounds are outside.
    const __m256i ix = _mm256_sub_epi32(_mm512_cvttpd_epi32(fu), x0);
    const __m256i iy = _mm256_sub_epi32(_mm512_cvttpd_epi32(fv), y0);
    const __mmask8 ok = front & _mm256_cmple_epu32_mask(ix, bw) & _mm256_cmple_epu32_mask(iy, bh);
    if (!ok) return 0;
    const __m256i word =
        _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(iy, 3), tilesX), _mm256_srli_epi32(ix, 3));
    const __m256i bit = _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(iy, seven), 3), _mm256_and_si256(ix, seven));
    const __m512i words = _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), ok, word, bits, 8);
    return _mm512_mask_test_epi64_mask(ok, _mm512_srlv_epi64(words, _mm512_cvtepu32_epi64(bit)), _mm512_set1_epi64(1));
  }
};

// insideBatch with AVX-512, 8 points per vector, only the vectors holding a
// lane asked for. The projection is inside()'s: the same products and sums
// in the same order (IEEE, no contraction), so z, a and b are its bits.
DOME_AVX512 inline uint64_t insideBatchAvx512(const double* P, const SilhouetteViews::MaskBits& m, const double* X,
                                       const double* Y, const double* Z, uint64_t lanes) {
  if (m.x1 < m.x0) return 0;  // an empty mask
  const __m512d p0 = _mm512_set1_pd(P[0]), p1 = _mm512_set1_pd(P[1]), p2 = _mm512_set1_pd(P[2]),
                p3 = _mm512_set1_pd(P[3]), p4 = _mm512_set1_pd(P[4]), p5 = _mm512_set1_pd(P[5]),
                p6 = _mm512_set1_pd(P[6]), p7 = _mm512_set1_pd(P[7]), p8 = _mm512_set1_pd(P[8]),
                p9 = _mm512_set1_pd(P[9]), p10 = _mm512_set1_pd(P[10]), p11 = _mm512_set1_pd(P[11]);
  const Verdicts8 verdicts(m);
  uint64_t result = 0;
  for (uint64_t todo = lanes; todo;) {
    const int q = __builtin_ctzll(todo) >> 3;
    const __mmask8 asked = __mmask8(lanes >> (8 * q));
    todo &= ~(uint64_t(0xff) << (8 * q));
    const __m512d x = _mm512_loadu_pd(X + 8 * q), y = _mm512_loadu_pd(Y + 8 * q), zz = _mm512_loadu_pd(Z + 8 * q);
    const __m512d z = dot8(p8, p9, p10, p11, x, y, zz), a = dot8(p0, p1, p2, p3, x, y, zz),
                  b = dot8(p4, p5, p6, p7, x, y, zz);
    result |= uint64_t(verdicts(z, a, b, asked)) << (8 * q);
  }
  return result;
}

// The same for the centres of a 4 x 4 x 4 block (lane i + 4 j + 16 k at
// xs[i], ys[j], zs[k]): a product like P[0] * X takes only 4 values over
// the block, so each is computed once (the same product, the same bits)
// and only the sums are per point, in inside()'s order.
DOME_AVX512 inline uint64_t insideBlockAvx512(const double* P, const SilhouetteViews::MaskBits& m, const double* xs,
                                       const double* ys, const double* zs, uint64_t lanes) {
  if (m.x1 < m.x0) return 0;
  const Verdicts8 verdicts(m);
  // Lane n of vector q: i = n % 4, j = 2 (q % 2) + n / 4, k = q / 2.
  const __m512d X = _mm512_broadcast_f64x4(_mm256_loadu_pd(xs));
  const __m512d Y0 = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_set1_pd(ys[0])), _mm256_set1_pd(ys[1]), 1);
  const __m512d Y1 = _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_set1_pd(ys[2])), _mm256_set1_pd(ys[3]), 1);
  __m512d tx[3], ty[3][2], tz[3][4], td[3];
  for (int o = 0; o < 3; ++o) {  // rows of P: 2 (depth), 0 (u), 1 (v)
    const double* row = P + 4 * (o == 0 ? 2 : o - 1);
    tx[o] = _mm512_mul_pd(_mm512_set1_pd(row[0]), X);
    ty[o][0] = _mm512_mul_pd(_mm512_set1_pd(row[1]), Y0);
    ty[o][1] = _mm512_mul_pd(_mm512_set1_pd(row[1]), Y1);
    for (int k = 0; k < 4; ++k) tz[o][k] = _mm512_mul_pd(_mm512_set1_pd(row[2]), _mm512_set1_pd(zs[k]));
    td[o] = _mm512_set1_pd(row[3]);
  }
  uint64_t result = 0;
  for (uint64_t todo = lanes; todo;) {
    const int q = __builtin_ctzll(todo) >> 3;
    const __mmask8 asked = __mmask8(lanes >> (8 * q));
    todo &= ~(uint64_t(0xff) << (8 * q));
    const int h = q & 1, k = q >> 1;
    __m512d t[3];
    for (int o = 0; o < 3; ++o) t[o] = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(tx[o], ty[o][h]), tz[o][k]), td[o]);
    result |= uint64_t(verdicts(t[0], t[1], t[2], asked)) << (8 * q);
  }
  return result;
}

// ViewProjection::boundRect (undistorted) for 8 boxes, the same operations
// in the same order (so the same rectangles); `valid` as its return value.
DOME_AVX512 inline void boundRects8(const double* P, __m512d cx, __m512d cy, __m512d cz, __m512d sx, __m512d sy,
                                    __m512d sz, double marginPx, double depthEpsilon, int32_t* x0, int32_t* y0,
                                    int32_t* x1, int32_t* y1, __mmask8& valid, __mmask8& behind) {
  const __m512d p0 = _mm512_set1_pd(P[0]), p1 = _mm512_set1_pd(P[1]), p2 = _mm512_set1_pd(P[2]),
                p3 = _mm512_set1_pd(P[3]), p4 = _mm512_set1_pd(P[4]), p5 = _mm512_set1_pd(P[5]),
                p6 = _mm512_set1_pd(P[6]), p7 = _mm512_set1_pd(P[7]), p8 = _mm512_set1_pd(P[8]),
                p9 = _mm512_set1_pd(P[9]), p10 = _mm512_set1_pd(P[10]), p11 = _mm512_set1_pd(P[11]);
  const __m512d lo = _mm512_set1_pd(-1e6), hi = _mm512_set1_pd(1e6), half = _mm512_set1_pd(0.5),
                one = _mm512_set1_pd(1.0), slack = _mm512_set1_pd(1e-12), margin = _mm512_set1_pd(marginPx);
  const __m512d zc = dot8(p8, p9, p10, p11, cx, cy, cz);
  const __m512d zr = _mm512_add_pd(
      _mm512_add_pd(_mm512_mul_pd(_mm512_abs_pd(p8), sx), _mm512_mul_pd(_mm512_abs_pd(p9), sy)),
      _mm512_mul_pd(_mm512_abs_pd(p10), sz));
  const __m512d zMin = _mm512_sub_pd(zc, zr);
  behind = _mm512_cmp_pd_mask(_mm512_add_pd(zc, zr), _mm512_set1_pd(-depthEpsilon), _CMP_LT_OQ);
  valid = _mm512_cmp_pd_mask(zMin, _mm512_set1_pd(depthEpsilon), _CMP_GT_OQ);
  const __m512d rc = _mm512_div_pd(one, zc), rMin = _mm512_div_pd(one, zMin);
  const __m512d uc = _mm512_mul_pd(dot8(p0, p1, p2, p3, cx, cy, cz), rc);
  const __m512d vc = _mm512_mul_pd(dot8(p4, p5, p6, p7, cx, cy, cz), rc);
  const __m512d du = spreadOf(uc, p0, p1, p2, p8, p9, p10, sx, sy, sz, rMin);
  const __m512d dv = spreadOf(vc, p4, p5, p6, p8, p9, p10, sx, sy, sz, rMin);
  const __m512d eu = _mm512_mul_pd(slack, _mm512_add_pd(_mm512_abs_pd(uc), du));
  const __m512d ev = _mm512_mul_pd(slack, _mm512_add_pd(_mm512_abs_pd(vc), dv));
  storeIndex8(x0, _mm512_sub_pd(_mm512_sub_pd(_mm512_sub_pd(uc, du), eu), margin), lo, hi, half);
  storeIndex8(y0, _mm512_sub_pd(_mm512_sub_pd(_mm512_sub_pd(vc, dv), ev), margin), lo, hi, half);
  storeIndex8(x1, _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(uc, du), eu), margin), lo, hi, half);
  storeIndex8(y1, _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(vc, dv), ev), margin), lo, hi, half);
}

// boundRects8 over boxes idx[0, count) of arrays c, s (axis a of box i:
// c[a][i], s[a][i]); count <= 64. state[n]: 2 when rect n is valid, else 0
// when the box is behind the camera, 1 when it straddles the camera plane.
DOME_AVX512 inline void boundRectsAvx512(const double* P, const double* const c[3], const double* const s[3],
                                         const uint16_t* idx, int count, double marginPx, double depthEpsilon,
                                         int32_t* x0, int32_t* y0, int32_t* x1, int32_t* y1, uint8_t* state) {
  alignas(32) int32_t at[64];
  for (int n = 0; n < count; ++n) at[n] = idx[n];
  for (int n = count; n < ((count + 7) & ~7); ++n) at[n] = at[0];
  for (int n = 0; n < count; n += 8) {
    const __m256i i = _mm256_load_si256(reinterpret_cast<const __m256i*>(at + n));
    __mmask8 valid, behind;
    boundRects8(P, _mm512_i32gather_pd(i, c[0], 8), _mm512_i32gather_pd(i, c[1], 8), _mm512_i32gather_pd(i, c[2], 8),
                _mm512_i32gather_pd(i, s[0], 8), _mm512_i32gather_pd(i, s[1], 8), _mm512_i32gather_pd(i, s[2], 8),
                marginPx, depthEpsilon, x0 + n, y0 + n, x1 + n, y1 + n, valid, behind);
    for (int k = 0; k < 8; ++k) state[n + k] = (valid >> k) & 1 ? 2 : (behind >> k) & 1 ? 0 : 1;
  }
}

inline bool hasAvx512() {
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512dq");
  return yes;
}
#pragma GCC diagnostic pop

}  // namespace dome::recon::avx512
#endif
