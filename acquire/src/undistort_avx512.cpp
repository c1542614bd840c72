#include "undistort_avx512.h"

// GCC 12's AVX-512 headers trip -Wmaybe-uninitialized on their own
// _mm512_undefined_* placeholders (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <Eigen/LU>
#include <algorithm>
#include <stdexcept>
#include <immintrin.h>

namespace dome::acquire::detail {

#define DOME_AVX512 __attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,fma")))

bool haveAvx512() {
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("fma");
  return yes;
}

namespace {

// The lens model for sixteen output pixels of row y from column x: the
// source row y0 and column x0 of each lane's top-left corner, their
// fractions, and which lanes fall inside the source (as samplePixel does).
struct Lens16 {
  __m512 kx, rowX, ny, k1, k2, k3, p1, p2, fx, sk, cx, fy, cy, lo, hiX, hiY, xMax, yMax;
  __m512i x0Max, y0Max;
  DOME_AVX512 Lens16(const Camera& camera, int w, int h, int y) {
    const Eigen::Matrix3f Kinv = camera.K.inverse().cast<float>();
    ny = _mm512_set1_ps(Kinv(1, 1) * float(y) + Kinv(1, 2));
    rowX = _mm512_set1_ps(Kinv(0, 1) * float(y) + Kinv(0, 2));
    kx = _mm512_set1_ps(Kinv(0, 0));
    k1 = _mm512_set1_ps(float(camera.distortion[0])), k2 = _mm512_set1_ps(float(camera.distortion[1]));
    k3 = _mm512_set1_ps(float(camera.distortion[4]));
    p1 = _mm512_set1_ps(float(camera.distortion[2])), p2 = _mm512_set1_ps(float(camera.distortion[3]));
    fx = _mm512_set1_ps(float(camera.K(0, 0))), sk = _mm512_set1_ps(float(camera.K(0, 1)));
    cx = _mm512_set1_ps(float(camera.K(0, 2))), fy = _mm512_set1_ps(float(camera.K(1, 1)));
    cy = _mm512_set1_ps(float(camera.K(1, 2)));
    lo = _mm512_set1_ps(-0.5f), hiX = _mm512_set1_ps(float(w) - 0.5f), hiY = _mm512_set1_ps(float(h) - 0.5f);
    xMax = _mm512_set1_ps(float(w - 1)), yMax = _mm512_set1_ps(float(h - 1));
    x0Max = _mm512_set1_epi32(w - 2), y0Max = _mm512_set1_epi32(h - 2);
  }
  struct Sample {
    __m512i x0, y0;
    __m512 ax, ay;
    __mmask16 inside;
  };
  DOME_AVX512 Sample at(int x, __mmask16 lanes) const {
    const __m512 one = _mm512_set1_ps(1.f), two = _mm512_set1_ps(2.f), zero = _mm512_setzero_ps();
    const __m512i steps = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    const __m512 px = _mm512_cvtepi32_ps(_mm512_add_epi32(_mm512_set1_epi32(x), steps));
    const __m512 nx = _mm512_fmadd_ps(kx, px, rowX);
    const __m512 r2 = _mm512_fmadd_ps(nx, nx, _mm512_mul_ps(ny, ny));
    const __m512 radial = _mm512_fmadd_ps(r2, _mm512_fmadd_ps(r2, _mm512_fmadd_ps(r2, k3, k2), k1), one);
    const __m512 nxny = _mm512_mul_ps(nx, ny);
    const __m512 xd = _mm512_fmadd_ps(nx, radial, _mm512_fmadd_ps(_mm512_mul_ps(two, p1), nxny,
                                                               _mm512_mul_ps(p2, _mm512_fmadd_ps(two, _mm512_mul_ps(nx, nx), r2))));
    const __m512 yd = _mm512_fmadd_ps(ny, radial, _mm512_fmadd_ps(p1, _mm512_fmadd_ps(two, _mm512_mul_ps(ny, ny), r2),
                                                               _mm512_mul_ps(_mm512_mul_ps(two, p2), nxny)));
    __m512 sx = _mm512_fmadd_ps(fx, xd, _mm512_fmadd_ps(sk, yd, cx));
    __m512 sy = _mm512_fmadd_ps(fy, yd, cy);
    Sample s;
    s.inside = lanes & _mm512_cmp_ps_mask(sx, lo, _CMP_GE_OQ) & _mm512_cmp_ps_mask(sx, hiX, _CMP_LE_OQ) &
               _mm512_cmp_ps_mask(sy, lo, _CMP_GE_OQ) & _mm512_cmp_ps_mask(sy, hiY, _CMP_LE_OQ);
    sx = _mm512_min_ps(_mm512_max_ps(sx, zero), xMax);
    sy = _mm512_min_ps(_mm512_max_ps(sy, zero), yMax);
    s.x0 = _mm512_min_epi32(_mm512_cvttps_epi32(sx), x0Max);
    s.y0 = _mm512_min_epi32(_mm512_cvttps_epi32(sy), y0Max);
    s.ax = _mm512_sub_ps(sx, _mm512_cvtepi32_ps(s.x0));
    s.ay = _mm512_sub_ps(sy, _mm512_cvtepi32_ps(s.y0));
    return s;
  }
};

DOME_AVX512 __mmask16 lanesFrom(int x, int w) { return w - x >= 16 ? __mmask16(0xffff) : __mmask16((1u << (w - x)) - 1); }

// The ring depth the lens needs: output rows are made in order and source
// rows linearised on demand, so when row y is made every row up to the
// deepest one needed so far (+1 for the bilinear pair) is done, and the
// ring must still hold the shallowest row y needs.
DOME_AVX512 int ringRowsFor(const UndistortJob& job) {
  int deepest = -1, need = 2;
  for (int y = 0; y < job.h; ++y) {
    const Lens16 lens(*job.camera, job.w, job.h, y);
    int ylo = job.h, yhi = -1;
    for (int x = 0; x < job.w; x += 16) {
      const Lens16::Sample s = lens.at(x, lanesFrom(x, job.w));
      if (!s.inside) continue;
      ylo = std::min(ylo, _mm512_mask_reduce_min_epi32(s.inside, s.y0));
      yhi = std::max(yhi, _mm512_mask_reduce_max_epi32(s.inside, s.y0));
    }
    if (yhi < 0) continue;
    deepest = std::max(deepest, yhi + 1);
    need = std::max(need, deepest + 1 - ylo);
  }
  int rows = 4;
  while (rows < need) rows *= 2;
  return rows;
}

DOME_AVX512 void lineariseRow(const UndistortJob& job, LinearPlanes& planes, int y) {
  const int w = job.w;
  const int* pixels = reinterpret_cast<const int*>(job.rgbx) + size_t(y) * w;
  const size_t slot = size_t(y & (planes.rows - 1));
  float* out[3];
  for (int c = 0; c < 3; ++c) out[c] = planes.values.data() + (size_t(c) * planes.rows + slot) * planes.stride;
  const __m512i byteMask = _mm512_set1_epi32(0xff), steps = _mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 33, 36, 39, 42, 45);
  for (int x = 0; x < w; x += 16) {
    const __mmask16 lanes = w - x >= 16 ? __mmask16(0xffff) : __mmask16((1u << (w - x)) - 1);
    const __m512i packed = _mm512_maskz_loadu_epi32(lanes, pixels + x);
    for (int c = 0; c < 3; ++c) {
      __m512i index = _mm512_and_si512(_mm512_srli_epi32(packed, 8 * c), byteMask);
      __m512 v = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), lanes, index, job.table[c], 4);
      if (job.dark) {
        const __m512i at = _mm512_add_epi32(_mm512_set1_epi32(int((size_t(y) * w + x) * 3 + c)), steps);
        v = _mm512_sub_ps(v, _mm512_mask_i32gather_ps(_mm512_setzero_ps(), lanes, at, job.dark, 4));
      }
      _mm512_mask_storeu_ps(out[c] + x, lanes, v);
    }
  }
}

}  // namespace

DOME_AVX512 void preparePlanes(const UndistortJob& job, LinearPlanes& planes) {
  const Camera& c = *job.camera;
  std::vector<double> lens = {double(job.w), double(job.h)};
  lens.insert(lens.end(), c.K.data(), c.K.data() + 9);
  lens.insert(lens.end(), c.distortion.begin(), c.distortion.end());
  auto found = planes.ringRows.find(lens);
  if (found == planes.ringRows.end()) found = planes.ringRows.emplace(lens, ringRowsFor(job)).first;
  // 32 spare floats a row: a window of 32 starting at the last pair still fits.
  const int stride = (job.w + 32 + 15) / 16 * 16;
  const size_t size = size_t(3) * size_t(found->second) * size_t(stride);
  if (planes.values.size() < size) planes.values.assign(size, 0.f);
  planes.stride = stride;
  planes.rows = found->second;
  planes.done = 0;
}

DOME_AVX512 void undistortRowAvx512(const UndistortJob& job, LinearPlanes& planes, int y, float* r, float* g, float* b) {
  const int w = job.w, stride = planes.stride, ringMask = planes.rows - 1;
  const float* plane[3];
  for (int c = 0; c < 3; ++c) plane[c] = planes.values.data() + size_t(c) * planes.rows * stride;
  const Lens16 lens(*job.camera, w, job.h, y);
  const __m512 zero = _mm512_setzero_ps();
  const __m512i oneI = _mm512_set1_epi32(1), vstride = _mm512_set1_epi32(stride), vmask = _mm512_set1_epi32(ringMask);
  __m512 m[9];
  for (int i = 0; i < 9; ++i) m[i] = _mm512_set1_ps(job.colour[i]);
  float* outPlanes[3] = {r, g, b};
  for (int x = 0; x < w; x += 16) {
    const __mmask16 lanes = lanesFrom(x, w);
    const Lens16::Sample s = lens.at(x, lanes);
    if (!s.inside) {
      for (int c = 0; c < 3; ++c) _mm512_mask_storeu_ps(outPlanes[c] + x, lanes, zero);
      continue;
    }
    // The rows and columns the group's inside lanes read.
    const int xlo = _mm512_mask_reduce_min_epi32(s.inside, s.x0), xhi = _mm512_mask_reduce_max_epi32(s.inside, s.x0);
    const int ylo = _mm512_mask_reduce_min_epi32(s.inside, s.y0), yhi = _mm512_mask_reduce_max_epi32(s.inside, s.y0);
    while (planes.done <= yhi + 1) lineariseRow(job, planes, planes.done++);
    if (ylo < planes.done - planes.rows) throw std::logic_error("undistortRowAvx512: ring of linear rows too shallow");
    // Corners per channel: top-left, top-right, bottom-left, bottom-right.
    __m512 corner[3][4];
    if (xhi - xlo <= 30 && yhi - ylo <= 1) {
      ++planes.windowGroups;
      const __m512i i0 = _mm512_sub_epi32(s.x0, _mm512_set1_epi32(xlo)), i1 = _mm512_add_epi32(i0, oneI);
      const __mmask16 upper = _mm512_cmpeq_epi32_mask(s.y0, _mm512_set1_epi32(ylo));  // lanes whose top row is ylo
      const size_t rowA = size_t(ylo & ringMask) * stride + xlo, rowB = size_t((ylo + 1) & ringMask) * stride + xlo,
                   rowC = size_t((ylo + 2) & ringMask) * stride + xlo;
      for (int c = 0; c < 3; ++c) {
        const float* p = plane[c];
        const __m512 a0 = _mm512_loadu_ps(p + rowA), a1 = _mm512_loadu_ps(p + rowA + 16);
        const __m512 b0 = _mm512_loadu_ps(p + rowB), b1 = _mm512_loadu_ps(p + rowB + 16);
        const __m512 aL = _mm512_permutex2var_ps(a0, i0, a1), aR = _mm512_permutex2var_ps(a0, i1, a1);
        const __m512 bL = _mm512_permutex2var_ps(b0, i0, b1), bR = _mm512_permutex2var_ps(b0, i1, b1);
        if (yhi == ylo) {
          corner[c][0] = aL, corner[c][1] = aR, corner[c][2] = bL, corner[c][3] = bR;
        } else {
          const __m512 c0 = _mm512_loadu_ps(p + rowC), c1 = _mm512_loadu_ps(p + rowC + 16);
          const __m512 cL = _mm512_permutex2var_ps(c0, i0, c1), cR = _mm512_permutex2var_ps(c0, i1, c1);
          corner[c][0] = _mm512_mask_blend_ps(upper, bL, aL);
          corner[c][1] = _mm512_mask_blend_ps(upper, bR, aR);
          corner[c][2] = _mm512_mask_blend_ps(upper, cL, bL);
          corner[c][3] = _mm512_mask_blend_ps(upper, cR, bR);
        }
      }
    } else {
      ++planes.gatherGroups;
      const __m512i top = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_and_si512(s.y0, vmask), vstride), s.x0);
      const __m512i bottom =
          _mm512_add_epi32(_mm512_mullo_epi32(_mm512_and_si512(_mm512_add_epi32(s.y0, oneI), vmask), vstride), s.x0);
      const __m512i at[4] = {top, _mm512_add_epi32(top, oneI), bottom, _mm512_add_epi32(bottom, oneI)};
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 4; ++k) corner[c][k] = _mm512_mask_i32gather_ps(zero, s.inside, at[k], plane[c], 4);
    }
    __m512 rgb[3];
    for (int c = 0; c < 3; ++c) {
      const __m512 top = _mm512_fmadd_ps(s.ax, _mm512_sub_ps(corner[c][1], corner[c][0]), corner[c][0]);
      const __m512 bottom = _mm512_fmadd_ps(s.ax, _mm512_sub_ps(corner[c][3], corner[c][2]), corner[c][2]);
      rgb[c] = _mm512_fmadd_ps(s.ay, _mm512_sub_ps(bottom, top), top);
    }
    for (int c = 0; c < 3; ++c) {
      __m512 v = _mm512_mul_ps(m[3 * c], rgb[0]);
      v = _mm512_fmadd_ps(m[3 * c + 1], rgb[1], v);
      v = _mm512_fmadd_ps(m[3 * c + 2], rgb[2], v);
      _mm512_mask_storeu_ps(outPlanes[c] + x, lanes, _mm512_maskz_mov_ps(s.inside, v));
    }
  }
}

}  // namespace dome::acquire::detail
