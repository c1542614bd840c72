// Where a segment between an inside and an outside point first leaves one
// view's silhouette (internal to the marching-cubes refinement,
// surface_refinement.cpp).
#pragma once
#include "dome/recon/silhouette_views.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace dome::recon::mc {

// SilhouetteViews::maskBit from the view's public level-0 bits (an empty
// mask has no inside pixel).
inline bool maskAt(const SilhouetteViews::MaskBits& m, int ix, int iy) {
  const unsigned x = unsigned(ix - m.x0), y = unsigned(iy - m.y0);
  if (m.x1 < m.x0 || x > unsigned(m.x1 - m.x0) || y > unsigned(m.y1 - m.y0)) return false;
  return (m.bits[size_t(y >> 3) * m.tilesX + (x >> 3)] >> (((y & 7) << 3) | (x & 7))) & 1;
}

// The pixel walk of exitAlong from the ends' projections (u0, v0), (u1, v1)
// and depths z0, z1 > 0 in an undistorted view: the fraction of the 3D
// segment where it first leaves the silhouette, in `t`; false when rounding
// at a pixel corner leaves it undecided (then bisect).
inline bool walkExit(const SilhouetteViews::MaskBits& m, double u0, double v0, double u1, double v1, double z0,
                     double z1, double& t) {
  int cx = ViewProjection::indexOfPixel(u0), cy = ViewProjection::indexOfPixel(v0);
  const int ex = ViewProjection::indexOfPixel(u1), ey = ViewProjection::indexOfPixel(v1);
  if (!maskAt(m, cx, cy)) {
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
    if (!maskAt(m, cx, cy)) {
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

// The segments of one view at once, bit for bit exitAlong's walk: for
// segment list[k] (k < n) with inside end (ends[0], ends[1], ends[2])[list[k]]
// and outside end (ends[3], ends[4], ends[5])[list[k]], in an undistorted
// view, best[list[k]] = min(best[list[k]], its exit) where the walk decides
// it; the others (an end not in front of the camera, or the walk undecided)
// are appended to `undecided` (their count is returned) for bisection. The
// list must not repeat a segment. `vector` false: the scalar reference
// (otherwise AVX-512 where the CPU has it; the same results, tested).
int walkSegments(const ViewProjection& p, const SilhouetteViews::MaskBits& m, const uint32_t* list, int n,
                 const double* const ends[6], double* best, uint32_t* undecided, bool vector = true);

// Whether walkSegments takes the AVX-512 path on this CPU.
bool walkSegmentsVectorised();

}  // namespace dome::recon::mc
