#include "dome/recon/silhouette_views.h"

#include "dome/datasets/error.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

namespace dome::recon {

namespace {

// Interval arithmetic for enclosing the lens distortion over a rectangle of
// normalised coordinates: the natural interval extension of a polynomial
// contains its range, and is monotone under inclusion (a sub-rectangle gets a
// sub-interval), which is what lets a brick's rectangle bound its voxels'.
struct Interval {
  double lo, hi;
};
Interval operator+(Interval a, Interval b) { return {a.lo + b.lo, a.hi + b.hi}; }
Interval operator+(double s, Interval a) { return {s + a.lo, s + a.hi}; }
Interval operator*(Interval a, Interval b) {
  double p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}
Interval operator*(double s, Interval a) { return s >= 0 ? Interval{s * a.lo, s * a.hi} : Interval{s * a.hi, s * a.lo}; }
Interval square(Interval a) {
  if (a.lo >= 0) return {a.lo * a.lo, a.hi * a.hi};
  if (a.hi <= 0) return {a.hi * a.hi, a.lo * a.lo};
  return {0.0, std::max(a.lo * a.lo, a.hi * a.hi)};
}

// Blocks of 2 MiB-aligned memory the kernel may back with huge pages
// (lookups into the tables are scattered: 4 KiB pages cost TLB misses).
void* allocateHugePages(size_t bytes) {
  const size_t hugePage = size_t(2) << 20;
  bytes = std::max<size_t>((bytes + hugePage - 1) / hugePage * hugePage, hugePage);
  void* block = std::aligned_alloc(hugePage, bytes);
  if (!block) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  madvise(block, bytes, MADV_HUGEPAGE);
#endif
  return block;
}

constexpr double kDepthEpsilon = 1e-9;  // metres: boxes this close to a camera plane are not classified

}  // namespace

ViewProjection::ViewProjection(const Camera& camera) {
  const Eigen::Matrix3d& K = camera.K;
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1 || !(K(0, 0) > 0) || !(K(1, 1) > 0))
    throw InputError("camera " + std::to_string(camera.id) + ": K must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
  width = camera.width;
  height = camera.height;
  distorted = camera.hasDistortion();
  fx = K(0, 0), fy = K(1, 1), skew = K(0, 1), cx = K(0, 2), cy = K(1, 2);
  k1 = camera.distortion[0], k2 = camera.distortion[1], p1 = camera.distortion[2], p2 = camera.distortion[3],
  k3 = camera.distortion[4];
  Eigen::Matrix<double, 3, 4> Rt;
  Rt.leftCols<3>() = camera.R;
  Rt.col(3) = camera.t;
  Eigen::Matrix<double, 3, 4> M = distorted ? Rt : Eigen::Matrix<double, 3, 4>(K * Rt);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) P[r * 4 + c] = M(r, c);
}

bool ViewProjection::pixel(const Eigen::Vector3d& X, double& u, double& v) const {
  double z = P[8] * X.x() + P[9] * X.y() + P[10] * X.z() + P[11];
  if (!(z > 0)) return false;
  double a = P[0] * X.x() + P[1] * X.y() + P[2] * X.z() + P[3];
  double b = P[4] * X.x() + P[5] * X.y() + P[6] * X.z() + P[7];
  if (!distorted) {
    u = a / z;
    v = b / z;
    return true;
  }
  double x = a / z, y = b / z;
  double r2 = x * x + y * y;
  double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  u = fx * xd + skew * yd + cx;
  v = fy * yd + cy;
  return true;
}

bool ViewProjection::pixelIndex(const Eigen::Vector3d& X, int& ix, int& iy) const {
  double u, v;
  if (!pixel(X, u, v)) return false;
  // Clamp before converting so far-away projections cannot overflow int.
  ix = int(std::floor(std::clamp(u, -1e6, 1e6) + 0.5));
  iy = int(std::floor(std::clamp(v, -1e6, 1e6) + 0.5));
  return true;
}

bool ViewProjection::boxRect(const Eigen::AlignedBox3d& box, double marginPx, PixelRect& rect, bool& behind) const {
  double zMin = 1e300, zMax = -1e300;
  double aMin = 1e300, aMax = -1e300, bMin = 1e300, bMax = -1e300;
  Eigen::Vector3d corners[8];
  for (int c = 0; c < 8; ++c) {
    corners[c] = {c & 1 ? box.max().x() : box.min().x(), c & 2 ? box.max().y() : box.min().y(),
                  c & 4 ? box.max().z() : box.min().z()};
    double z = depth(corners[c]);
    zMin = std::min(zMin, z), zMax = std::max(zMax, z);
  }
  behind = zMax < -kDepthEpsilon;
  if (!(zMin > kDepthEpsilon)) return false;
  // In front of the camera the projection is a projective map, so the image of
  // the box is the convex hull of its corners' images: their bounds suffice.
  for (const Eigen::Vector3d& X : corners) {
    double z = depth(X);
    double a = (P[0] * X.x() + P[1] * X.y() + P[2] * X.z() + P[3]) / z;
    double b = (P[4] * X.x() + P[5] * X.y() + P[6] * X.z() + P[7]) / z;
    aMin = std::min(aMin, a), aMax = std::max(aMax, a);
    bMin = std::min(bMin, b), bMax = std::max(bMax, b);
  }
  double uMin = aMin, uMax = aMax, vMin = bMin, vMax = bMax;
  if (distorted) {
    Interval x{aMin, aMax}, y{bMin, bMax};
    Interval r2 = square(x) + square(y);
    Interval radial = 1.0 + r2 * (k1 + r2 * (k2 + k3 * r2));
    Interval xy = x * y;
    Interval xd = x * radial + (2 * p1) * xy + p2 * (r2 + 2.0 * square(x));
    Interval yd = y * radial + p1 * (r2 + 2.0 * square(y)) + (2 * p2) * xy;
    Interval u = fx * xd + skew * yd + Interval{cx, cx};
    Interval v = fy * yd + Interval{cy, cy};
    uMin = u.lo, uMax = u.hi, vMin = v.lo, vMax = v.hi;
  }
  auto index = [](double p) { return int(std::floor(std::clamp(p, -1e6, 1e6) + 0.5)); };
  rect = {index(uMin - marginPx), index(vMin - marginPx), index(uMax + marginPx), index(vMax + marginPx)};
  return true;
}

SilhouetteViews::SilhouetteViews(std::vector<Camera> camerasIn, std::vector<Mask> masksIn)
    : cameras_(std::move(camerasIn)), masks_(std::move(masksIn)) {
  const std::vector<Camera>& cameras = cameras_;
  const std::vector<Mask>& masks = masks_;
  if (cameras.size() != masks.size()) throw std::invalid_argument("SilhouetteViews: one mask per camera");
  for (size_t v = 0; v < cameras.size(); ++v) {
    projections_.emplace_back(cameras[v]);
    if (masks[v].width != cameras[v].width || masks[v].height != cameras[v].height)
      throw InputError("camera " + std::to_string(cameras[v].id) + ": mask size differs from the camera's image size");
  }
  sats_.resize(cameras.size());
  // Bounds of the inside pixels, row by row, 8 bytes at a time.
#pragma omp parallel for schedule(dynamic, 1)
  for (int v = 0; v < int(cameras.size()); ++v) {
    const Mask& m = masks_[v];
    PixelRect b{m.width, m.height, -1, -1};
    for (int y = 0; y < m.height; ++y) {
      const uint8_t* row = &m.pixels[size_t(y) * m.width];
      int first = -1, last = -1, x = 0;
      for (; x + 8 <= m.width; x += 8) {
        uint64_t word;
        std::memcpy(&word, row + x, 8);
        if (word) break;
      }
      for (; x < m.width; ++x)
        if (row[x]) {
          first = x;
          break;
        }
      if (first < 0) continue;
      for (int xr = m.width - 1; xr >= first; --xr)
        if (row[xr]) {
          last = xr;
          break;
        }
      b.x0 = std::min(b.x0, first), b.x1 = std::max(b.x1, last);
      b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y);
    }
    sats_[v].bounds = b;
  }
  size_t total = 0;
  for (Sat& sat : sats_) {
    sat.offset = total;
    if (!sat.bounds.empty())
      total += size_t(sat.bounds.x1 - sat.bounds.x0 + 2) * (sat.bounds.y1 - sat.bounds.y0 + 2);
  }
  size_t totalWords = 0;
  for (Sat& sat : sats_) {
    sat.bitOffset = totalWords;
    if (sat.bounds.empty()) continue;
    sat.bitStride = size_t(sat.bounds.x1 - sat.bounds.x0 + 1);
    totalWords += (sat.bitStride * (sat.bounds.y1 - sat.bounds.y0 + 1) + 63) / 64;
  }
  satStorage_.reset(static_cast<uint32_t*>(allocateHugePages(total * sizeof(uint32_t))));
  bits_.reset(static_cast<uint64_t*>(allocateHugePages((totalWords + 1) * sizeof(uint64_t))));
  std::memset(bits_.get(), 0, (totalWords + 1) * sizeof(uint64_t));
#pragma omp parallel for schedule(dynamic, 1)
  for (int v = 0; v < int(cameras.size()); ++v) {
    const Mask& m = masks_[v];
    const Sat& sat = sats_[v];
    const PixelRect& b = sat.bounds;
    if (b.empty()) continue;
    int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
    uint32_t* table = satStorage_.get() + sat.offset;
    std::fill(table, table + (w + 1), 0u);
    for (int y = 0; y < h; ++y) {
      const uint8_t* row = &m.pixels[size_t(y + b.y0) * m.width + b.x0];
      const uint32_t* above = table + size_t(y) * (w + 1);
      uint32_t* out = table + size_t(y + 1) * (w + 1);
      uint32_t run = 0;
      out[0] = 0;
      uint64_t* bits = bits_.get() + sat.bitOffset;
      const size_t rowBit = size_t(y) * sat.bitStride;
      for (int x = 0; x < w; ++x) {
        const uint32_t in = row[x] != 0;
        run += in;
        out[x + 1] = above[x + 1] + run;
        if (in) bits[(rowBit + x) >> 6] |= uint64_t(1) << ((rowBit + x) & 63);
      }
    }
  }
}

void SilhouetteViews::FreeDeleter::operator()(void* p) const { std::free(p); }

size_t SilhouetteViews::insideInRect(size_t v, PixelRect r, size_t* clippedArea) const {
  const ViewProjection& p = projections_[v];
  r.x0 = std::max(r.x0, 0), r.y0 = std::max(r.y0, 0);
  r.x1 = std::min(r.x1, p.width - 1), r.y1 = std::min(r.y1, p.height - 1);
  if (clippedArea) *clippedArea = r.empty() ? 0 : size_t(r.x1 - r.x0 + 1) * (r.y1 - r.y0 + 1);
  const Sat& sat = sats_[v];
  r.x0 = std::max(r.x0, sat.bounds.x0), r.y0 = std::max(r.y0, sat.bounds.y0);
  r.x1 = std::min(r.x1, sat.bounds.x1), r.y1 = std::min(r.y1, sat.bounds.y1);
  if (r.empty()) return 0;
  const size_t stride = size_t(sat.bounds.x1 - sat.bounds.x0 + 2);
  size_t x0 = r.x0 - sat.bounds.x0, x1 = r.x1 - sat.bounds.x0 + 1;
  size_t y0 = r.y0 - sat.bounds.y0, y1 = r.y1 - sat.bounds.y0 + 1;
  const uint32_t* t = satStorage_.get() + sat.offset;
  return size_t(t[y1 * stride + x1]) - t[y0 * stride + x1] - t[y1 * stride + x0] + t[y0 * stride + x0];
}

Coverage SilhouetteViews::classifyCenters(size_t v, const Eigen::AlignedBox3d& box) const {
  PixelRect r;
  bool behind;
  const ViewProjection& p = projections_[v];
  if (!p.boxRect(box, kBoxMarginPx, r, behind)) return behind ? Coverage::Outside : Coverage::Mixed;
  size_t area;
  size_t in = insideInRect(v, r, &area);
  if (in == 0) return Coverage::Outside;
  bool inFrame = r.x0 >= 0 && r.y0 >= 0 && r.x1 < p.width && r.y1 < p.height;
  if (inFrame && in == area) return Coverage::Inside;
  return Coverage::Mixed;
}

bool SilhouetteViews::footprintInside(size_t v, const Eigen::AlignedBox3d& voxel) const {
  PixelRect r;
  bool behind;
  if (!projections_[v].boxRect(voxel, kPointMarginPx, r, behind)) return !behind;
  return insideInRect(v, r) > 0;
}

Coverage SilhouetteViews::classifyFootprints(size_t v, const Eigen::AlignedBox3d& centers,
                                             const Eigen::AlignedBox3d& cubes) const {
  PixelRect r;
  bool behind;
  if (projections_[v].boxRect(cubes, kBoxMarginPx, r, behind)) {
    if (insideInRect(v, r) == 0) return Coverage::Outside;
  } else if (behind) {
    return Coverage::Outside;
  }
  // Every voxel's footprint contains its centre's pixel, so centres all
  // inside means every voxel is kept.
  return classifyCenters(v, centers) == Coverage::Inside ? Coverage::Inside : Coverage::Mixed;
}

}  // namespace dome::recon
