#include "edge_exit.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define DOME_WALK_AVX512 1
#include <immintrin.h>
#endif

namespace dome::recon::mc {

double bisectExit(const SilhouetteViews& views, size_t v, const Eigen::Vector3d& pin, const Eigen::Vector3d& pout,
                  int steps) {
  double a = 0, z = 1;
  for (int s = 0; s < std::max(steps, 1); ++s) {
    double mid = 0.5 * (a + z);
    if (views.inside(v, pin + mid * (pout - pin))) a = mid;
    else z = mid;
  }
  return 0.5 * (a + z);
}

// Where the segment from `pin` (inside view v) to `pout` (outside it) first
// leaves the silhouette, as a fraction of the segment. Undistorted, with
// both ends in front of the camera, the segment projects to a straight
// segment: walk the pixels it crosses (pixel k spans [k - 1/2, k + 1/2)) to
// the first outside one, and map the crossing back to 3D exactly
// (perspective: t = s z0 / ((1 - s) z1 + s z0) for image fraction s). Else
// bisect `steps` times.
double exitAlong(const SilhouetteViews& views, size_t v, const Eigen::Vector3d& pin, const Eigen::Vector3d& pout,
                 int steps) {
  const ViewProjection& p = views.projection(v);
  const double z0 = p.depth(pin), z1 = p.depth(pout);
  if (!p.distorted && z0 > 0 && z1 > 0) {
    const double* P = p.P;
    // Reciprocals: the walk needs the crossing, not the definition's exact pixel.
    const double r0 = 1 / z0, r1 = 1 / z1;
    const double u0 = (P[0] * pin.x() + P[1] * pin.y() + P[2] * pin.z() + P[3]) * r0;
    const double v0 = (P[4] * pin.x() + P[5] * pin.y() + P[6] * pin.z() + P[7]) * r0;
    const double u1 = (P[0] * pout.x() + P[1] * pout.y() + P[2] * pout.z() + P[3]) * r1;
    const double v1 = (P[4] * pout.x() + P[5] * pout.y() + P[6] * pout.z() + P[7]) * r1;
    double t;
    if (walkExit(views.maskBits(v), u0, v0, u1, v1, z0, z1, t)) return t;
  }
  return bisectExit(views, v, pin, pout, steps);
}

namespace {

// exitAlong's walk per segment, with its expressions (the reference).
int walkSegmentsScalar(const ViewProjection& p, const SilhouetteViews::MaskBits& m, const uint32_t* list, int n,
                       const double* const e[6], double* best, uint32_t* undecided) {
  const double* P = p.P;
  int count = 0;
  for (int k = 0; k < n; ++k) {
    const uint32_t q = list[k];
    const double x0 = e[0][q], y0 = e[1][q], w0 = e[2][q], x1 = e[3][q], y1 = e[4][q], w1 = e[5][q];
    const double z0 = P[8] * x0 + P[9] * y0 + P[10] * w0 + P[11];
    const double z1 = P[8] * x1 + P[9] * y1 + P[10] * w1 + P[11];
    double t;
    if (z0 > 0 && z1 > 0) {
      const double r0 = 1 / z0, r1 = 1 / z1;
      const double u0 = (P[0] * x0 + P[1] * y0 + P[2] * w0 + P[3]) * r0;
      const double v0 = (P[4] * x0 + P[5] * y0 + P[6] * w0 + P[7]) * r0;
      const double u1 = (P[0] * x1 + P[1] * y1 + P[2] * w1 + P[3]) * r1;
      const double v1 = (P[4] * x1 + P[5] * y1 + P[6] * w1 + P[7]) * r1;
      if (walkExit(m, u0, v0, u1, v1, z0, z1, t)) {
        best[q] = std::min(best[q], t);
        continue;
      }
    }
    undecided[count++] = q;
  }
  return count;
}

#if defined(DOME_WALK_AVX512)
// GCC 12 warns about the vector arguments of the inline helpers (no ABI
// crosses a file) and about the intrinsics' own undefined-value idiom; both
// are reported at the end of the file, so the pragmas are not popped.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#define DOME_AVX512 __attribute__((target("avx512f,avx512vl,avx512dq"), always_inline)) inline

// ViewProjection::indexOfPixel on 8 lanes: std::clamp's two comparisons,
// + 0.5, truncation and the floor correction (the same IEEE operations).
DOME_AVX512 __m256i indexOfPixel8(__m512d p) {
  const __m512d lo = _mm512_set1_pd(-1e6), hi = _mm512_set1_pd(1e6);
  p = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(p, lo, _CMP_LT_OQ), p, lo);
  p = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(hi, p, _CMP_LT_OQ), p, hi);
  const __m512d y = _mm512_add_pd(p, _mm512_set1_pd(0.5));
  const __m256i t = _mm512_cvttpd_epi32(y);
  const __mmask8 above = _mm512_cmp_pd_mask(_mm512_cvtepi32_pd(t), y, _CMP_GT_OQ);
  return _mm256_mask_sub_epi32(t, above, t, _mm256_set1_epi32(1));
}

struct Mask8 {
  const uint64_t* bits;
  __m256i x0, y0, bw, bh, tilesX;
  __mmask8 any;  // 0 for an empty mask
};

// maskAt on the lanes of `k`.
DOME_AVX512 __mmask8 maskAt8(const Mask8& m, __mmask8 k, __m256i ix, __m256i iy) {
  const __m256i x = _mm256_sub_epi32(ix, m.x0), y = _mm256_sub_epi32(iy, m.y0);
  const __mmask8 ok = _mm256_mask_cmple_epu32_mask(k & m.any, x, m.bw) & _mm256_cmple_epu32_mask(y, m.bh);
  const __m256i word = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(y, 3), m.tilesX), _mm256_srli_epi32(x, 3));
  const __m256i bit = _mm256_or_si256(_mm256_slli_epi32(_mm256_and_si256(y, _mm256_set1_epi32(7)), 3),
                                      _mm256_and_si256(x, _mm256_set1_epi32(7)));
  const __m512i w = _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), ok, word, m.bits, 8);
  return _mm512_mask_test_epi64_mask(ok, _mm512_srlv_epi64(w, _mm512_cvtepu32_epi64(bit)), _mm512_set1_epi64(1));
}

DOME_AVX512 __m512d dot4(const __m512d* P, int r, __m512d x, __m512d y, __m512d w) {
  // P[r] x + P[r + 1] y + P[r + 2] w + P[r + 3], left to right, no fused multiply-add.
  return _mm512_add_pd(
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(P[r], x), _mm512_mul_pd(P[r + 1], y)), _mm512_mul_pd(P[r + 2], w)),
      P[r + 3]);
}

// One batch of 8 segments walked in step: the lanes still walking, those
// decided (exit in t) and those left undecided.
struct Walk8 {
  __m256i q, cx, cy, ex, ey, sx, sy, guard;
  __m512d z0, z1, nextX, nextY, stepX, stepY, t;
  __mmask8 active, decided, fail;
};

struct WalkConstants {
  __m512d P[12];
  Mask8 m;
};

DOME_AVX512 void walkStart(const WalkConstants& w, const uint32_t* list, int count, const double* const e[6], Walk8& s) {
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), half = _mm512_set1_pd(0.5);
  const __m512d inf = _mm512_set1_pd(std::numeric_limits<double>::infinity());
  const __m256i one32 = _mm256_set1_epi32(1), minusOne32 = _mm256_set1_epi32(-1);
  const __mmask8 lanes = count >= 8 ? 0xff : __mmask8((1u << count) - 1);
  s.q = _mm256_maskz_loadu_epi32(lanes, list);
  __m512d c[6];
  for (int d = 0; d < 6; ++d) c[d] = _mm512_mask_i32gather_pd(zero, lanes, s.q, e[d], 8);
  const __m512d* P = w.P;
  s.z0 = dot4(P, 8, c[0], c[1], c[2]), s.z1 = dot4(P, 8, c[3], c[4], c[5]);
  const __mmask8 front =
      _mm512_mask_cmp_pd_mask(lanes, s.z0, zero, _CMP_GT_OQ) & _mm512_cmp_pd_mask(s.z1, zero, _CMP_GT_OQ);
  s.fail = lanes & ~front;
  const __m512d r0 = _mm512_div_pd(one, s.z0), r1 = _mm512_div_pd(one, s.z1);
  const __m512d u0 = _mm512_mul_pd(dot4(P, 0, c[0], c[1], c[2]), r0), v0 = _mm512_mul_pd(dot4(P, 4, c[0], c[1], c[2]), r0);
  const __m512d u1 = _mm512_mul_pd(dot4(P, 0, c[3], c[4], c[5]), r1), v1 = _mm512_mul_pd(dot4(P, 4, c[3], c[4], c[5]), r1);
  s.cx = indexOfPixel8(u0), s.cy = indexOfPixel8(v0);
  s.ex = indexOfPixel8(u1), s.ey = indexOfPixel8(v1);
  const __mmask8 in0 = maskAt8(w.m, front, s.cx, s.cy);
  s.decided = front & ~in0;  // t = 0
  s.t = zero;
  s.active = in0;
  const __m512d du = _mm512_sub_pd(u1, u0), dv = _mm512_sub_pd(v1, v0);
  const __mmask8 px = _mm512_cmp_pd_mask(du, zero, _CMP_GT_OQ), py = _mm512_cmp_pd_mask(dv, zero, _CMP_GT_OQ);
  const __m512d sxd = _mm512_mask_blend_pd(px, _mm512_set1_pd(-1.0), one);
  const __m512d syd = _mm512_mask_blend_pd(py, _mm512_set1_pd(-1.0), one);
  s.sx = _mm256_mask_blend_epi32(px, minusOne32, one32), s.sy = _mm256_mask_blend_epi32(py, minusOne32, one32);
  const __mmask8 nzx = _mm512_cmp_pd_mask(du, zero, _CMP_NEQ_UQ), nzy = _mm512_cmp_pd_mask(dv, zero, _CMP_NEQ_UQ);
  const __m512d signBit = _mm512_set1_pd(-0.0);
  s.stepX = _mm512_mask_div_pd(inf, nzx, one, _mm512_andnot_pd(signBit, du));
  s.stepY = _mm512_mask_div_pd(inf, nzy, one, _mm512_andnot_pd(signBit, dv));
  // (c + 0.5 s - u0) * s * step
  s.nextX = _mm512_mask_mul_pd(
      inf, nzx, _mm512_mul_pd(_mm512_sub_pd(_mm512_add_pd(_mm512_cvtepi32_pd(s.cx), _mm512_mul_pd(half, sxd)), u0), sxd),
      s.stepX);
  s.nextY = _mm512_mask_mul_pd(
      inf, nzy, _mm512_mul_pd(_mm512_sub_pd(_mm512_add_pd(_mm512_cvtepi32_pd(s.cy), _mm512_mul_pd(half, syd)), v0), syd),
      s.stepY);
  s.guard = _mm256_add_epi32(
      _mm256_add_epi32(_mm256_abs_epi32(_mm256_sub_epi32(s.ex, s.cx)), _mm256_abs_epi32(_mm256_sub_epi32(s.ey, s.cy))),
      _mm256_set1_epi32(2));
}

// One step of walkExit's loop on the active lanes (none: no effect).
DOME_AVX512 void walkStep(const WalkConstants& w, Walk8& s) {
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  const __mmask8 go = _mm256_mask_cmpgt_epi32_mask(s.active, s.guard, _mm256_setzero_si256()) &
                      (_mm256_cmpneq_epi32_mask(s.cx, s.ex) | _mm256_cmpneq_epi32_mask(s.cy, s.ey));
  s.fail |= s.active & ~go;
  const __mmask8 xs = _mm512_mask_cmp_pd_mask(go, s.nextX, s.nextY, _CMP_LT_OQ), ys = go & ~xs;
  const __m512d step = _mm512_mask_blend_pd(xs, s.nextY, s.nextX);
  s.cx = _mm256_mask_add_epi32(s.cx, xs, s.cx, s.sx), s.nextX = _mm512_mask_add_pd(s.nextX, xs, s.nextX, s.stepX);
  s.cy = _mm256_mask_add_epi32(s.cy, ys, s.cy, s.sy), s.nextY = _mm512_mask_add_pd(s.nextY, ys, s.nextY, s.stepY);
  const __mmask8 within = _mm512_mask_cmp_pd_mask(go, step, one, _CMP_LE_OQ);
  s.fail |= go & ~within;
  const __mmask8 stays = maskAt8(w.m, within, s.cx, s.cy), leaves = within & ~stays;
  // std::clamp(s, 0, 1) (s <= 1 here), then s z0 / ((1 - s) z1 + s z0).
  const __m512d sc = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(step, zero, _CMP_LT_OQ), step, zero);
  const __m512d sz0 = _mm512_mul_pd(sc, s.z0);
  s.t = _mm512_mask_div_pd(s.t, leaves, sz0, _mm512_add_pd(_mm512_mul_pd(_mm512_sub_pd(one, sc), s.z1), sz0));
  s.decided |= leaves;
  s.active = stays;
  s.guard = _mm256_sub_epi32(s.guard, _mm256_set1_epi32(1));
}

// best = std::min(best, t) where decided (replaced where t < best); the undecided appended.
DOME_AVX512 int walkFinish(const Walk8& s, double* best, uint32_t* undecided) {
  const __m512d b = _mm512_mask_i32gather_pd(_mm512_setzero_pd(), s.decided, s.q, best, 8);
  _mm512_mask_i32scatter_pd(best, s.decided & _mm512_cmp_pd_mask(s.t, b, _CMP_LT_OQ), s.q, s.t, 8);
  _mm256_mask_compressstoreu_epi32(undecided, s.fail, s.q);
  return __builtin_popcount(unsigned(s.fail));
}

__attribute__((target("avx512f,avx512vl,avx512dq"))) int walkSegmentsAvx512(
    const ViewProjection& p, const SilhouetteViews::MaskBits& mb, const uint32_t* list, int n, const double* const e[6],
    double* best, uint32_t* undecided) {
  WalkConstants w;
  for (int r = 0; r < 12; ++r) w.P[r] = _mm512_set1_pd(p.P[r]);
  Mask8& m = w.m;
  m.bits = mb.bits;
  m.x0 = _mm256_set1_epi32(mb.x0), m.y0 = _mm256_set1_epi32(mb.y0);
  m.bw = _mm256_set1_epi32(int(unsigned(mb.x1 - mb.x0))), m.bh = _mm256_set1_epi32(int(unsigned(mb.y1 - mb.y0)));
  m.tilesX = _mm256_set1_epi32(mb.tilesX);
  m.any = mb.x1 < mb.x0 ? 0 : 0xff;
  int count = 0;
  // Two batches at a time: their look-ups (gathers, the walk's latency) overlap.
  for (int k = 0; k < n; k += 16) {
    Walk8 a, b;
    walkStart(w, list + k, n - k, e, a);
    if (n - k > 8) {
      walkStart(w, list + k + 8, n - k - 8, e, b);
      while (a.active | b.active) walkStep(w, a), walkStep(w, b);
      count += walkFinish(a, best, undecided + count);
      count += walkFinish(b, best, undecided + count);
    } else {
      while (a.active) walkStep(w, a);
      count += walkFinish(a, best, undecided + count);
    }
  }
  return count;
}
#undef DOME_AVX512

bool hasAvx512() {
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512dq");
  return yes;
}
#endif

}  // namespace

bool walkSegmentsVectorised() {
#if defined(DOME_WALK_AVX512)
  return hasAvx512();
#else
  return false;
#endif
}

int walkSegments(const ViewProjection& p, const SilhouetteViews::MaskBits& m, const uint32_t* list, int n,
                 const double* const ends[6], double* best, uint32_t* undecided, bool vector) {
#if defined(DOME_WALK_AVX512)
  if (vector && hasAvx512()) return walkSegmentsAvx512(p, m, list, n, ends, best, undecided);
#endif
  return walkSegmentsScalar(p, m, list, n, ends, best, undecided);
}

}  // namespace dome::recon::mc
