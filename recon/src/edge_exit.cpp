#include "edge_exit.h"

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
    if (walkExit(views, v, u0, v0, u1, v1, z0, z1, t)) return t;
  }
  return bisectExit(views, v, pin, pout, steps);
}

// exitAlong's projections for n segments of one view at once (the same
// expressions, over arrays, so that they vectorise with the same bits).
// e[0..5]: the ends' x, y, z (inside end, then outside end); out[0..5]:
// z0, z1, u0, v0, u1, v1.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void projectSegments(const double* P, int n, const double* __restrict x0, const double* __restrict y0,
                     const double* __restrict w0, const double* __restrict x1, const double* __restrict y1,
                     const double* __restrict w1, double* __restrict z0, double* __restrict z1,
                     double* __restrict u0, double* __restrict v0, double* __restrict u1, double* __restrict v1) {
  for (int k = 0; k < n; ++k) {
    z0[k] = P[8] * x0[k] + P[9] * y0[k] + P[10] * w0[k] + P[11];
    z1[k] = P[8] * x1[k] + P[9] * y1[k] + P[10] * w1[k] + P[11];
    const double r0 = 1 / z0[k], r1 = 1 / z1[k];
    u0[k] = (P[0] * x0[k] + P[1] * y0[k] + P[2] * w0[k] + P[3]) * r0;
    v0[k] = (P[4] * x0[k] + P[5] * y0[k] + P[6] * w0[k] + P[7]) * r0;
    u1[k] = (P[0] * x1[k] + P[1] * y1[k] + P[2] * w1[k] + P[3]) * r1;
    v1[k] = (P[4] * x1[k] + P[5] * y1[k] + P[6] * w1[k] + P[7]) * r1;
  }
}

}  // namespace dome::recon::mc
