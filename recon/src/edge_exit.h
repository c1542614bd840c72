// Where a segment between an inside and an outside point first leaves one
// view's silhouette (internal to marching_cubes.cpp: the refinement of
// marching-cubes vertices).
#pragma once
#include "dome/recon/silhouette_views.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace dome::recon::mc {

// The pixel walk of exitAlong from the ends' projections (u0, v0), (u1, v1)
// and depths z0, z1 > 0 in an undistorted view: the fraction of the 3D
// segment where it first leaves the silhouette, in `t`; false when rounding
// at a pixel corner leaves it undecided (then bisect).
inline bool walkExit(const SilhouetteViews& views, size_t v, double u0, double v0, double u1, double v1, double z0,
                     double z1, double& t) {
  int cx = ViewProjection::indexOfPixel(u0), cy = ViewProjection::indexOfPixel(v0);
  const int ex = ViewProjection::indexOfPixel(u1), ey = ViewProjection::indexOfPixel(v1);
  if (!views.maskBit(v, cx, cy)) {
    t = 0.0;
    return true;
  }
  const double du = u1 - u0, dv = v1 - v0;
  const int sx = du > 0 ? 1 : -1, sy = dv > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double stepX = du != 0 ? 1 / std::abs(du) : inf, stepY = dv != 0 ? 1 / std::abs(dv) : inf;
  double nextX = du != 0 ? (cx + 0.5 * sx - u0) * sx * stepX : inf, nextY = dv != 0 ? (cy + 0.5 * sy - v0) * sy * stepY : inf;
  for (int guard = std::abs(ex - cx) + std::abs(ey - cy) + 2; guard > 0 && (cx != ex || cy != ey); --guard) {
    double s;
    if (nextX < nextY) s = nextX, cx += sx, nextX += stepX;
    else s = nextY, cy += sy, nextY += stepY;
    if (!(s <= 1)) break;
    if (!views.maskBit(v, cx, cy)) {
      s = std::clamp(s, 0.0, 1.0);
      t = s * z0 / ((1 - s) * z1 + s * z0);
      return true;
    }
  }
  return false;
}

// Bisection against view v's point test, `steps` times (at least once).
double bisectExit(const SilhouetteViews& views, size_t v, const Eigen::Vector3d& pin, const Eigen::Vector3d& pout,
                  int steps);

// Where the segment from `pin` (inside view v) to `pout` (outside it) first
// leaves the silhouette, as a fraction of the segment: exact by walkExit when
// the view is undistorted and both ends are in front of it, else by bisection.
double exitAlong(const SilhouetteViews& views, size_t v, const Eigen::Vector3d& pin, const Eigen::Vector3d& pout,
                 int steps);

// exitAlong's projections for n segments of one view at once (the same
// expressions over arrays, so that they vectorise with the same bits):
// inside ends (x0, y0, w0), outside ends (x1, y1, w1); out: depths z0, z1
// and pixel coordinates (u0, v0), (u1, v1).
void projectSegments(const double* P, int n, const double* __restrict x0, const double* __restrict y0,
                     const double* __restrict w0, const double* __restrict x1, const double* __restrict y1,
                     const double* __restrict w1, double* __restrict z0, double* __restrict z1,
                     double* __restrict u0, double* __restrict v0, double* __restrict u1, double* __restrict v1);

}  // namespace dome::recon::mc
