#include "undistort_avx2.h"

#include <Eigen/LU>
#include <immintrin.h>

namespace dome::acquire::detail {

__attribute__((target("avx2,fma"))) void undistortRowAvx2(const UndistortJob& job, int y, float* r, float* g, float* b) {
  const Camera& camera = *job.camera;
  const int w = job.w, h = job.h;
  const Eigen::Matrix3f Kinv = camera.K.inverse().cast<float>();
  const float k1 = float(camera.distortion[0]), k2 = float(camera.distortion[1]), p1 = float(camera.distortion[2]),
              p2 = float(camera.distortion[3]), k3 = float(camera.distortion[4]);
  const __m256 ny = _mm256_set1_ps(Kinv(1, 1) * float(y) + Kinv(1, 2));
  const __m256 rowX = _mm256_set1_ps(Kinv(0, 1) * float(y) + Kinv(0, 2));
  const __m256 kx = _mm256_set1_ps(Kinv(0, 0));
  const __m256 one = _mm256_set1_ps(1.f), two = _mm256_set1_ps(2.f);
  const __m256 vk1 = _mm256_set1_ps(k1), vk2 = _mm256_set1_ps(k2), vk3 = _mm256_set1_ps(k3);
  const __m256 vp1 = _mm256_set1_ps(p1), vp2 = _mm256_set1_ps(p2);
  const __m256 fx = _mm256_set1_ps(float(camera.K(0, 0))), sk = _mm256_set1_ps(float(camera.K(0, 1)));
  const __m256 cx = _mm256_set1_ps(float(camera.K(0, 2))), fy = _mm256_set1_ps(float(camera.K(1, 1)));
  const __m256 cy = _mm256_set1_ps(float(camera.K(1, 2)));
  const __m256 lo = _mm256_set1_ps(-0.5f), hiX = _mm256_set1_ps(float(w) - 0.5f), hiY = _mm256_set1_ps(float(h) - 0.5f);
  const __m256 zero = _mm256_setzero_ps(), xMax = _mm256_set1_ps(float(w - 1)), yMax = _mm256_set1_ps(float(h - 1));
  const __m256i x0Max = _mm256_set1_epi32(w - 2), y0Max = _mm256_set1_epi32(h - 2);
  const __m256i width = _mm256_set1_epi32(w), three = _mm256_set1_epi32(3), byteMask = _mm256_set1_epi32(0xff);
  const __m256i steps = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256 m[9];
  for (int i = 0; i < 9; ++i) m[i] = _mm256_set1_ps(job.colour[i]);
  const int* pixels = reinterpret_cast<const int*>(job.rgbx);
  for (int x = 0; x + 8 <= w; x += 8) {
    __m256 px = _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(x), steps));
    __m256 nx = _mm256_fmadd_ps(kx, px, rowX);
    __m256 r2 = _mm256_fmadd_ps(nx, nx, _mm256_mul_ps(ny, ny));
    __m256 radial = _mm256_fmadd_ps(r2, _mm256_fmadd_ps(r2, _mm256_fmadd_ps(r2, vk3, vk2), vk1), one);
    __m256 nxny = _mm256_mul_ps(nx, ny);
    __m256 xd = _mm256_fmadd_ps(nx, radial, _mm256_fmadd_ps(_mm256_mul_ps(two, vp1), nxny,
                                                             _mm256_mul_ps(vp2, _mm256_fmadd_ps(two, _mm256_mul_ps(nx, nx), r2))));
    __m256 yd = _mm256_fmadd_ps(ny, radial, _mm256_fmadd_ps(vp1, _mm256_fmadd_ps(two, _mm256_mul_ps(ny, ny), r2),
                                                             _mm256_mul_ps(_mm256_mul_ps(two, vp2), nxny)));
    __m256 sx = _mm256_fmadd_ps(fx, xd, _mm256_fmadd_ps(sk, yd, cx));
    __m256 sy = _mm256_fmadd_ps(fy, yd, cy);
    __m256 inside = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(sx, lo, _CMP_GE_OQ), _mm256_cmp_ps(sx, hiX, _CMP_LE_OQ)),
                                  _mm256_and_ps(_mm256_cmp_ps(sy, lo, _CMP_GE_OQ), _mm256_cmp_ps(sy, hiY, _CMP_LE_OQ)));
    sx = _mm256_min_ps(_mm256_max_ps(sx, zero), xMax);
    sy = _mm256_min_ps(_mm256_max_ps(sy, zero), yMax);
    __m256i x0 = _mm256_min_epi32(_mm256_cvttps_epi32(sx), x0Max);
    __m256i y0 = _mm256_min_epi32(_mm256_cvttps_epi32(sy), y0Max);
    __m256 ax = _mm256_sub_ps(sx, _mm256_cvtepi32_ps(x0)), ay = _mm256_sub_ps(sy, _mm256_cvtepi32_ps(y0));
    __m256i i00 = _mm256_add_epi32(_mm256_mullo_epi32(y0, width), x0);
    __m256i corner[4] = {i00, _mm256_add_epi32(i00, _mm256_set1_epi32(1)), _mm256_add_epi32(i00, width),
                         _mm256_add_epi32(i00, _mm256_add_epi32(width, _mm256_set1_epi32(1)))};
    __m256 value[4][3];
    for (int k = 0; k < 4; ++k) {
      __m256i packed = _mm256_i32gather_epi32(pixels, corner[k], 4);
      for (int c = 0; c < 3; ++c) {
        __m256i index = c == 0 ? _mm256_and_si256(packed, byteMask) : _mm256_and_si256(_mm256_srli_epi32(packed, 8 * c), byteMask);
        value[k][c] = _mm256_i32gather_ps(job.table[c], index, 4);
      }
      if (job.dark) {
        __m256i at = _mm256_mullo_epi32(corner[k], three);
        for (int c = 0; c < 3; ++c) value[k][c] = _mm256_sub_ps(value[k][c], _mm256_i32gather_ps(job.dark + c, at, 4));
      }
    }
    __m256 rgb[3];
    for (int c = 0; c < 3; ++c) {
      __m256 top = _mm256_fmadd_ps(ax, _mm256_sub_ps(value[1][c], value[0][c]), value[0][c]);
      __m256 bottom = _mm256_fmadd_ps(ax, _mm256_sub_ps(value[3][c], value[2][c]), value[2][c]);
      rgb[c] = _mm256_fmadd_ps(ay, _mm256_sub_ps(bottom, top), top);
    }
    float* planes[3] = {r, g, b};
    for (int c = 0; c < 3; ++c) {
      __m256 v = _mm256_mul_ps(m[3 * c], rgb[0]);
      v = _mm256_fmadd_ps(m[3 * c + 1], rgb[1], v);
      v = _mm256_fmadd_ps(m[3 * c + 2], rgb[2], v);
      _mm256_storeu_ps(planes[c] + x, _mm256_and_ps(v, inside));
    }
  }
}

bool haveAvx2() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes;
}

}  // namespace dome::acquire::detail
