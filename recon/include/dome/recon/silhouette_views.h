// The silhouettes prepared for carving: each camera's projection in a form
// cheap to evaluate, its mask, and a summed-area table (SAT) of the mask so
// that any pixel rectangle is known to be all inside, all outside or mixed in
// four look-ups. The per-point tests here ARE the hull's definition: every
// carver (CPU hierarchical, CPU per-voxel, the refinement of mesh vertices)
// calls them, and the OpenGL carver mirrors them in its shader.
#pragma once
#include "dome/datasets/camera.h"
#include "dome/recon/silhouette.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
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
  bool pixel(const Eigen::Vector3d& X, double& u, double& v) const;
  // The pixel a point falls in (the one whose centre is nearest); false when behind.
  bool pixelIndex(const Eigen::Vector3d& X, int& ix, int& iy) const;
  // A rectangle of pixel indices containing pixelIndex of every point of the
  // box's convex hull, or nothing useful (returns false) when the box is not
  // entirely in front of the camera; `behind` is then set when it is entirely behind.
  bool boxRect(const Eigen::AlignedBox3d& box, double marginPx, PixelRect& rect, bool& behind) const;
};

class SilhouetteViews {
 public:
  SilhouetteViews() = default;
  // Builds the summed-area tables (OpenMP over views); pass the masks by
  // rvalue to avoid a copy.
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
    if (ix < 0 || iy < 0 || ix >= p.width || iy >= p.height) return false;
    // Read from the bit-packed copy of the mask over its inside bounds (outside
    // them the mask is 0): a few MB instead of a byte per pixel, which keeps
    // these scattered reads in cache.
    const Sat& s = sats_[v];
    if (ix < s.bounds.x0 || ix > s.bounds.x1 || iy < s.bounds.y0 || iy > s.bounds.y1) return false;
    size_t bit = size_t(iy - s.bounds.y0) * s.bitStride + size_t(ix - s.bounds.x0);
    return (bits_.get()[s.bitOffset + (bit >> 6)] >> (bit & 63)) & 1;
  }
  // Inside pixels of the rectangle (clipped to the frame), and its clipped area.
  size_t insideInRect(size_t v, PixelRect rect, size_t* clippedArea = nullptr) const;
  // Whether every point of the box's hull is inside (Inside), none is
  // (Outside), or it cannot be told from the rectangle (Mixed).
  Coverage classifyCenters(size_t v, const Eigen::AlignedBox3d& box) const;
  // The conservative test: a voxel is kept by a view unless no pixel of its
  // footprint (the rectangle around its projected cube) is inside; a cube
  // that straddles the camera plane is kept.
  bool footprintInside(size_t v, const Eigen::AlignedBox3d& voxel) const;
  // For a box of voxels: Outside when every voxel's footprint is outside,
  // Inside when every voxel is kept, else Mixed. `centers` is the hull of the
  // voxel centres, `cubes` the union of the voxel cubes.
  Coverage classifyFootprints(size_t v, const Eigen::AlignedBox3d& centers, const Eigen::AlignedBox3d& cubes) const;

 private:
  struct Sat {
    PixelRect bounds;  // bounding rectangle of the inside pixels (empty: none)
    size_t offset = 0; // of its (w+1) x (h+1) table over bounds in satStorage_
    size_t bitOffset = 0, bitStride = 0;  // the packed mask over bounds in bits_ (words; bits per row)
  };
  struct FreeDeleter {
    void operator()(void* p) const;
  };
  std::vector<Camera> cameras_;
  std::vector<ViewProjection> projections_;
  std::vector<Mask> masks_;
  std::vector<Sat> sats_;
  // All tables in one block on huge pages where the kernel allows: lookups
  // are scattered, and 4 KiB pages made TLB misses the carver's main cost.
  std::unique_ptr<uint32_t[], FreeDeleter> satStorage_;
  std::unique_ptr<uint64_t[], FreeDeleter> bits_;
};

// Margins (pixels) added around projected rectangles so that rounding in the
// per-point projection can never put a point's pixel outside its box's
// rectangle. Boxes of many voxels get twice the voxel margin, so a voxel's
// rectangle always lies inside its parent's.
constexpr double kPointMarginPx = 1e-6;
constexpr double kBoxMarginPx = 2e-6;

}  // namespace dome::recon
