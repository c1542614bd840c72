// The silhouettes prepared for carving: each camera's projection in a form
// cheap to evaluate, its mask, and a bit-packed min/max pyramid of the mask
// (per level, an "any inside" and an "all inside" bit per 2^l x 2^l cell,
// over the bounds of the inside pixels) so that a pixel rectangle is told all
// inside, all outside or mixed from a few rows of 64-bit words. A view's
// pyramid is ~1/4 of its mask's size in bits (tens of KB), so the scattered
// look-ups of carving stay in cache, and building it is one pass over the
// mask bytes. The per-point tests here ARE the hull's definition: every
// carver (CPU hierarchical, CPU per-voxel, the refinement of mesh vertices)
// calls them, and the OpenGL carver mirrors them in its shader.
#pragma once
#include "dome/datasets/camera.h"
#include "dome/recon/silhouette.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace dome::recon {

// Inclusive pixel-index rectangle.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

// How a set of points relates to one view.
enum class Coverage : uint8_t { Outside, Inside, Mixed };

struct ViewProjection {
  int width = 0, height = 0;
  bool distorted = false;
  double P[12];      // undistorted: K [R | t] (row-major 3x4); distorted: [R | t]
  double fx, fy, skew, cx, cy;
  double k1, k2, p1, p2, k3;

  explicit ViewProjection(const Camera& camera);  // InputError when K is not upper triangular with K22 = 1
  // Camera-space depth (> 0 in front).
  double depth(const Eigen::Vector3d& X) const { return P[8] * X.x() + P[9] * X.y() + P[10] * X.z() + P[11]; }
  // Continuous pixel coordinates of a point in front of the camera; false when behind (depth <= 0).
  bool pixel(const Eigen::Vector3d& X, double& u, double& v) const {
    double z = P[8] * X.x() + P[9] * X.y() + P[10] * X.z() + P[11];
    if (!(z > 0)) return false;
    double a = P[0] * X.x() + P[1] * X.y() + P[2] * X.z() + P[3];
    double b = P[4] * X.x() + P[5] * X.y() + P[6] * X.z() + P[7];
    if (!distorted) {
      u = a / z;
      v = b / z;
      return true;
    }
    distort(a / z, b / z, u, v);
    return true;
  }
  // The pixel a point falls in (the one whose centre is nearest); false when behind.
  bool pixelIndex(const Eigen::Vector3d& X, int& ix, int& iy) const {
    double u, v;
    if (!pixel(X, u, v)) return false;
    ix = indexOfPixel(u);
    iy = indexOfPixel(v);
    return true;
  }
  // floor(clamp(p, -1e6, 1e6) + 0.5): the clamp keeps far-away projections
  // from overflowing int; floor through truncation (bit-identical, and no
  // libm call on baseline x86-64).
  static int indexOfPixel(double p) {
    const double y = std::clamp(p, -1e6, 1e6) + 0.5;
    const int t = static_cast<int>(y);
    return t - (static_cast<double>(t) > y);
  }
  void distort(double x, double y, double& u, double& v) const;
  // A rectangle of pixel indices containing pixelIndex of every point of the
  // box's convex hull, or nothing useful (returns false) when the box is not
  // entirely in front of the camera; `behind` is then set when it is entirely behind.
  // The footprint of the conservative mode (and its definition): the
  // bounding rectangle of the 8 corners' projections.
  bool boxRect(const Eigen::AlignedBox3d& box, double marginPx, PixelRect& rect, bool& behind) const;
  // The same guarantee, cheaper and slightly looser (for classifying boxes):
  // from the centre's projection and a first-order bound of the box's spread
  // around it (|u - u_c| <= sum_i |A_i - u_c Z_i| s_i / z_min, exact for a
  // projective map), one projection instead of eight.
  bool boundRect(const Eigen::AlignedBox3d& box, double marginPx, PixelRect& rect, bool& behind) const;
  // The same from the centre c and half extents s (already widened for
  // rounding, see boxCenterAndHalfExtent), which boxes share between views.
  bool boundRect(const double c[3], const double s[3], double marginPx, PixelRect& rect, bool& behind) const;

 private:
  bool distortedRect(double xLo, double xHi, double yLo, double yHi, double marginPx, PixelRect& rect) const;
};

class SilhouetteViews {
 public:
  SilhouetteViews() = default;
  // Builds the mask pyramids (OpenMP over views); pass the masks by rvalue
  // to avoid a copy.
  SilhouetteViews(std::vector<Camera> cameras, std::vector<Mask> masks);

  size_t size() const { return projections_.size(); }
  const ViewProjection& projection(size_t v) const { return projections_[v]; }
  const Mask& mask(size_t v) const { return masks_[v]; }
  const Camera& camera(size_t v) const { return cameras_[v]; }

  // The hull's point test for one view: the point is in front of the camera
  // and its pixel lies in the frame and inside the silhouette.
  bool inside(size_t v, const Eigen::Vector3d& X) const {
    int ix, iy;
    const ViewProjection& p = projections_[v];
    if (!p.pixelIndex(X, ix, iy)) return false;
    return maskBit(v, ix, iy);
  }
  // inside() for up to 64 points (X, Y, Z: 64 entries each, all finite;
  // only those up to the highest lane asked for, rounded up to a multiple of
  // 8, are read): bit n is point n's verdict, for the points whose bit is set
  // in `lanes` (the others' bits are 0).
  uint64_t insideBatch(size_t v, const double* X, const double* Y, const double* Z, uint64_t lanes) const;
  // insideBatch for the centres of a 4 x 4 x 4 block: point n = i + 4 j + 16 k
  // is (xs[i], ys[j], zs[k]) (4 entries each). The same verdicts, cheaper: a
  // product of P with a coordinate is computed once per value.
  uint64_t insideBlock(size_t v, const double* xs, const double* ys, const double* zs, uint64_t lanes) const;
  // The mask at a pixel index (false outside the frame), from the bit-packed
  // copy over the inside bounds (outside them the mask is 0).
  bool maskBit(size_t v, int ix, int iy) const {
    const Pyramid& s = pyramids_[v];
    if (unsigned(ix - s.bounds.x0) > unsigned(s.bounds.x1 - s.bounds.x0) ||
        unsigned(iy - s.bounds.y0) > unsigned(s.bounds.y1 - s.bounds.y0))
      return false;
    const unsigned x = unsigned(ix - s.bounds.x0), y = unsigned(iy - s.bounds.y0);
    const uint64_t tile = storage_.get()[s.level[0].offset + size_t(y >> 3) * s.level[0].tilesX + (x >> 3)];
    return (tile >> (((y & 7) << 3) | (x & 7))) & 1;
  }
  // The level-0 bits for batched look-ups: with x' = x - x0, y' = y - y0,
  // pixel (x, y) of [x0, x1] x [y0, y1] is bit (y' % 8) * 8 + x' % 8 of word
  // (y' / 8) * tilesX + x' / 8 of `bits`; every other pixel is outside.
  struct MaskBits {
    const uint64_t* bits;
    int x0, y0, x1, y1, tilesX;
  };
  MaskBits maskBits(size_t v) const {
    const Pyramid& s = pyramids_[v];
    return {storage_.get() + s.level[0].offset, s.bounds.x0, s.bounds.y0, s.bounds.x1, s.bounds.y1, s.level[0].tilesX};
  }
  // Whether the rectangle (unclipped) has no inside pixel (Outside), is in
  // the frame with every pixel inside (Inside), or neither (Mixed). Exact when
  // `exact`; otherwise it may answer Mixed for a rectangle it would need more
  // than ~32 rows of words to decide (never a wrong Outside or Inside).
  Coverage rectCoverage(size_t v, const PixelRect& rect, bool exact = false) const;
  // Whether some pixel of the rectangle (clipped to the frame) is inside; exact.
  bool anyInside(size_t v, const PixelRect& rect) const { return rectCoverage(v, rect, true) != Coverage::Outside; }
  // Whether every point of the box's hull is inside (Inside), none is
  // (Outside), or it cannot be told from the rectangle (Mixed).
  Coverage classifyCenters(size_t v, const Eigen::AlignedBox3d& box) const;
  // The same for a box given as boundRect's centre and half extents.
  Coverage classifyCenters(size_t v, const double c[3], const double s[3]) const;
  // The same answers for the boxes idx[0, count) of arrays of centres and
  // half extents (axis a of box i: c[a][i], s[a][i]), out[n] for box idx[n];
  // the rectangles of 8 boxes at a time where the CPU has AVX-512.
  void classifyCentersBatch(size_t v, const double* const c[3], const double* const s[3], const uint16_t* idx,
                            size_t count, Coverage* out) const;
  // The conservative test: a voxel is kept by a view unless no pixel of its
  // footprint (the rectangle around its projected cube) is inside; a cube
  // that straddles the camera plane is kept.
  bool footprintInside(size_t v, const Eigen::AlignedBox3d& voxel) const;
  // For a box of voxels: Outside when every voxel's footprint is outside,
  // Inside when every voxel is kept, else Mixed. `centers` is the hull of the
  // voxel centres, `cubes` the union of the voxel cubes.
  Coverage classifyFootprints(size_t v, const Eigen::AlignedBox3d& centers, const Eigen::AlignedBox3d& cubes) const;

 private:
  uint64_t insideBatchVectorised(size_t v, const double* X, const double* Y, const double* Z, uint64_t lanes) const;
  static constexpr int kMaxLevels = 12;
  struct Pyramid {
    PixelRect bounds;  // bounding rectangle of the inside pixels (empty: none)
    int levels = 0;
    // Level l: w x h cells of 2^l x 2^l pixels from the bounds' corner, in
    // tiles of 8 x 8 cells (one word, bit 8 y + x; tiles row by row) so that
    // a rectangle touches few cache lines. Per cell two bits, "some pixel
    // inside" and "every pixel inside" (cells reaching past the bounds are not
    // all inside), in two adjacent words per tile; level 0 (the mask) has one.
    struct Level {
      int w = 0, h = 0, tilesX = 0, tilesY = 0;
      size_t offset = 0;  // in storage_
    } level[kMaxLevels];
  };
  struct FreeDeleter {
    void operator()(void* p) const;
  };
  std::vector<Camera> cameras_;
  std::vector<ViewProjection> projections_;
  std::vector<Mask> masks_;
  std::vector<Pyramid> pyramids_;
  // All pyramids in one block (allocateLarge).
  std::unique_ptr<uint64_t[], FreeDeleter> storage_;
};

// Centre and half extents of a box, the latter widened by a few ulps so that
// [c - s, c + s] contains the box despite the rounding of c and s.
inline void boxCenterAndHalfExtent(const Eigen::AlignedBox3d& box, double c[3], double s[3]) {
  for (int a = 0; a < 3; ++a) {
    const double lo = box.min()[a], hi = box.max()[a];
    c[a] = 0.5 * (lo + hi);
    s[a] = 0.5 * (hi - lo) + 1e-14 * (std::abs(lo) + std::abs(hi));
  }
}

// Margins (pixels) added around projected rectangles so that rounding in the
// per-point projection can never put a point's pixel outside its box's
// rectangle. Boxes of many voxels get twice the voxel margin, so a voxel's
// rectangle always lies inside its parent's.
constexpr double kPointMarginPx = 1e-6;
constexpr double kBoxMarginPx = 2e-6;

}  // namespace dome::recon
