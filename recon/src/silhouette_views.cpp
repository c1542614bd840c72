#include "dome/recon/silhouette_views.h"
#include "dome/recon/voxel_grid.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include "byte_bits.h"
#include "silhouette_avx512.h"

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

constexpr double kDepthEpsilon = 1e-9;  // metres: boxes this close to a camera plane are not classified

int pixelIndexOf(double p) { return ViewProjection::indexOfPixel(p); }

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

void ViewProjection::distort(double x, double y, double& u, double& v) const {
  double r2 = x * x + y * y;
  double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  u = fx * xd + skew * yd + cx;
  v = fy * yd + cy;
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
  if (distorted) return distortedRect(aMin, aMax, bMin, bMax, marginPx, rect);
  rect = {pixelIndexOf(aMin - marginPx), pixelIndexOf(bMin - marginPx), pixelIndexOf(aMax + marginPx),
          pixelIndexOf(bMax + marginPx)};
  return true;
}

bool ViewProjection::distortedRect(double xLo, double xHi, double yLo, double yHi, double marginPx,
                                   PixelRect& rect) const {
  Interval x{xLo, xHi}, y{yLo, yHi};
  Interval r2 = square(x) + square(y);
  Interval radial = 1.0 + r2 * (k1 + r2 * (k2 + k3 * r2));
  Interval xy = x * y;
  Interval xd = x * radial + (2 * p1) * xy + p2 * (r2 + 2.0 * square(x));
  Interval yd = y * radial + p1 * (r2 + 2.0 * square(y)) + (2 * p2) * xy;
  Interval u = fx * xd + skew * yd + Interval{cx, cx};
  Interval v = fy * yd + Interval{cy, cy};
  rect = {pixelIndexOf(u.lo - marginPx), pixelIndexOf(v.lo - marginPx), pixelIndexOf(u.hi + marginPx),
          pixelIndexOf(v.hi + marginPx)};
  return true;
}

bool ViewProjection::boundRect(const Eigen::AlignedBox3d& box, double marginPx, PixelRect& rect, bool& behind) const {
  double c[3], s[3];
  boxCenterAndHalfExtent(box, c, s);
  return boundRect(c, s, marginPx, rect, behind);
}

bool ViewProjection::boundRect(const double c[3], const double s[3], double marginPx, PixelRect& rect,
                               bool& behind) const {
  const double zc = P[8] * c[0] + P[9] * c[1] + P[10] * c[2] + P[11];
  const double zr = std::abs(P[8]) * s[0] + std::abs(P[9]) * s[1] + std::abs(P[10]) * s[2];
  const double zMin = zc - zr;
  behind = zc + zr < -kDepthEpsilon;
  if (!(zMin > kDepthEpsilon)) return false;
  // Reciprocals instead of four divisions: their rounding is covered below.
  const double rc = 1.0 / zc, rMin = 1.0 / zMin;
  const double uc = (P[0] * c[0] + P[1] * c[1] + P[2] * c[2] + P[3]) * rc;
  const double vc = (P[4] * c[0] + P[5] * c[1] + P[6] * c[2] + P[7]) * rc;
  // u(c + d) - u_c = (A - u_c Z) . d / z(c + d), with z >= zMin on the box.
  const double du =
      (std::abs(P[0] - uc * P[8]) * s[0] + std::abs(P[1] - uc * P[9]) * s[1] + std::abs(P[2] - uc * P[10]) * s[2]) *
      rMin;
  const double dv =
      (std::abs(P[4] - vc * P[8]) * s[0] + std::abs(P[5] - vc * P[9]) * s[1] + std::abs(P[6] - vc * P[10]) * s[2]) *
      rMin;
  // Relative slack for the rounding of these few operations (~1e-15 of the
  // values, far below the pixel margin at any sane scale).
  const double eu = 1e-12 * (std::abs(uc) + du), ev = 1e-12 * (std::abs(vc) + dv);
  if (distorted) return distortedRect(uc - du - eu, uc + du + eu, vc - dv - ev, vc + dv + ev, marginPx, rect);
  rect = {pixelIndexOf(uc - du - eu - marginPx), pixelIndexOf(vc - dv - ev - marginPx),
          pixelIndexOf(uc + du + eu + marginPx), pixelIndexOf(vc + dv + ev + marginPx)};
  return true;
}

namespace {

// Bits of one mask row: bit x of word x / 64 is pixel x (inside = nonzero byte).
#if defined(DOME_RECON_BYTE_BITS_AVX2)
// Whole words (chosen at run time where the CPU has AVX2).
__attribute__((target("avx2"))) int packWordsAvx2(const uint8_t* row, int width, uint64_t* out) {
  int x = 0;
  for (; x + 64 <= width; x += 64) out[x >> 6] = detail::nonzeroBits64Avx2(row + x);
  return x;
}
#endif

void packRow(const uint8_t* row, int width, uint64_t* out) {
  int x = 0;
#if defined(DOME_RECON_BYTE_BITS_AVX2)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) x = packWordsAvx2(row, width, out);
#endif
#if defined(__SSE2__)
  for (; x + 64 <= width; x += 64) out[x >> 6] = detail::nonzeroBits64Sse2(row + x);
#endif
  for (; x < width; x += 64) {
    uint64_t word = 0;
    for (int b = 0; b < 64 && x + b < width; ++b) word |= uint64_t(row[x + b] != 0) << b;
    out[x >> 6] = word;
  }
}

// Transposes 8 x 8 bytes: afterwards byte i of r[c] is what byte c of r[i] was.
inline void transposeBytes8(uint64_t r[8]) {
  constexpr uint64_t kMask[3] = {0x00ff00ff00ff00ffull, 0x0000ffff0000ffffull, 0x00000000ffffffffull};
  for (int s = 0; s < 3; ++s) {
    const int d = 1 << s;
    for (int i = 0; i < 8; ++i)
      if (!(i & d)) {
        const uint64_t t = ((r[i] >> (8 * d)) ^ r[i + d]) & kMask[s];
        r[i + d] ^= t;
        r[i] ^= t << (8 * d);
      }
  }
}

// Even bits of x, compacted into the low 32 bits.
inline uint64_t compactEven(uint64_t x) {
  x &= 0x5555555555555555ull;
  x = (x | (x >> 1)) & 0x3333333333333333ull;
  x = (x | (x >> 2)) & 0x0f0f0f0f0f0f0f0full;
  x = (x | (x >> 4)) & 0x00ff00ff00ff00ffull;
  x = (x | (x >> 8)) & 0x0000ffff0000ffffull;
  x = (x | (x >> 16)) & 0x00000000ffffffffull;
  return x;
}

}  // namespace

SilhouetteViews::SilhouetteViews(std::vector<Camera> camerasIn, std::vector<Mask> masksIn)
    : cameras_(std::move(camerasIn)), masks_(std::move(masksIn)) {
  if (cameras_.size() != masks_.size()) throw std::invalid_argument("SilhouetteViews: one mask per camera");
  for (size_t v = 0; v < cameras_.size(); ++v) {
    projections_.emplace_back(cameras_[v]);
    if (masks_[v].width != cameras_[v].width || masks_[v].height != cameras_[v].height)
      throw InputError("camera " + std::to_string(cameras_[v].id) + ": mask size differs from the camera's image size");
  }
  const int n = int(cameras_.size());
  pyramids_.resize(n);
  // Pass 1: pack every mask into full-frame bit rows (the one pass over the
  // mask bytes; into one reused buffer per thread, so no fresh pages), find
  // the inside bounds from the bits and keep the rows cropped to them (level 0).
  std::vector<std::unique_ptr<uint64_t[]>> crops(n);
#pragma omp parallel
  {
    std::vector<uint64_t> frame;
#pragma omp for schedule(dynamic, 1)
    for (int v = 0; v < n; ++v) {
      const Mask& m = masks_[v];
      const int frameWords = (m.width + 63) / 64;
      if (frame.size() < size_t(frameWords) * m.height) frame.resize(size_t(frameWords) * m.height);
      PixelRect b{m.width, m.height, -1, -1};
      for (int y = 0; y < m.height; ++y) {
        uint64_t* row = &frame[size_t(y) * frameWords];
        packRow(&m.pixels[size_t(y) * m.width], m.width, row);
        int first = -1, last = -1;
        for (int w = 0; w < frameWords; ++w)
          if (row[w]) {
            first = 64 * w + __builtin_ctzll(row[w]);
            break;
          }
        if (first < 0) continue;
        for (int w = frameWords - 1; w >= 0; --w)
          if (row[w]) {
            last = 64 * w + 63 - __builtin_clzll(row[w]);
            break;
          }
        b.x0 = std::min(b.x0, first), b.x1 = std::max(b.x1, last);
        b.y0 = std::min(b.y0, y), b.y1 = std::max(b.y1, y);
      }
      Pyramid& p = pyramids_[v];
      p.bounds = b;
      if (b.empty()) continue;
      int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
      p.levels = 0;
      while (p.levels < kMaxLevels) {
        Pyramid::Level& L = p.level[p.levels++];
        L.w = w, L.h = h, L.tilesX = (w + 7) / 8, L.tilesY = (h + 7) / 8;
        if (w <= 1 && h <= 1) break;
        w = (w + 1) / 2, h = (h + 1) / 2;
      }
      const Pyramid::Level& L0 = p.level[0];
      const int words0 = (L0.w + 63) / 64;
      const int shift = b.x0 & 63, first = b.x0 >> 6;
      const uint64_t lastMask = (L0.w & 63) ? (uint64_t(1) << (L0.w & 63)) - 1 : ~uint64_t(0);
      crops[v].reset(new uint64_t[size_t(words0) * L0.h + 1]);
      uint64_t* crop = crops[v].get();
      for (int y = 0; y < L0.h; ++y) {
        const uint64_t* src = &frame[size_t(y + b.y0) * frameWords];
        uint64_t* dst = crop + size_t(y) * words0;
        for (int w = 0; w < words0; ++w) {
          int s = first + w;
          uint64_t word = src[s] >> shift;
          if (shift && s + 1 < frameWords) word |= src[s + 1] << (64 - shift);
          dst[w] = word;
        }
        dst[words0 - 1] &= lastMask;
      }
      crop[size_t(words0) * L0.h] = 0;
    }
  }
  size_t total = 0;
  for (Pyramid& p : pyramids_)
    for (int l = 0; l < p.levels; ++l) {
      Pyramid::Level& L = p.level[l];
      L.offset = total;
      total += size_t(L.tilesX) * L.tilesY * (l == 0 ? 1 : 2);
    }
  storage_.reset(static_cast<uint64_t*>(allocateLarge((total + 1) * sizeof(uint64_t))));
  uint64_t* store = storage_.get();
  // Pass 2: reduce 2 x 2 cells per level, in row-major bit planes (level 0's
  // "all" plane is its "any" plane); then cut each level into tiles.
#pragma omp parallel
  {
    std::vector<uint64_t> anyPlane[2], allPlane[2];  // this level's and the last's, from level 1
#pragma omp for schedule(dynamic, 1)
    for (int v = 0; v < n; ++v) {
      const Pyramid& p = pyramids_[v];
      if (p.bounds.empty()) continue;
      const uint64_t *any = crops[v].get(), *all = any;
      for (int l = 0; l < p.levels; ++l) {
        const int cur = l & 1;
        const Pyramid::Level& L = p.level[l];
        const int words = (L.w + 63) / 64;
        if (l > 0) {
          const Pyramid::Level& A = p.level[l - 1];
          const int wordsA = (A.w + 63) / 64;
          const uint64_t *anyA = any, *allA = all;
          // Every word is written below (the one past the end too).
          if (anyPlane[cur].size() < size_t(words) * L.h + 1) {
            anyPlane[cur].resize(size_t(words) * L.h + 1);
            allPlane[cur].resize(size_t(words) * L.h + 1);
          }
          uint64_t *anyL = anyPlane[cur].data(), *allL = allPlane[cur].data();
          for (int y = 0; y < L.h; ++y) {
            const bool pair = 2 * y + 1 < A.h;  // a missing row holds outside pixels
            const uint64_t* any0 = &anyA[size_t(2 * y) * wordsA];
            const uint64_t* all0 = &allA[size_t(2 * y) * wordsA];
            for (int w = 0; w < words; ++w) {
              uint64_t anyWord = 0, allWord = 0;
              for (int half = 0; half < 2; ++half) {
                int sw = 2 * w + half;
                if (sw >= wordsA) break;
                uint64_t a = any0[sw] | (pair ? any0[sw + wordsA] : 0);
                uint64_t b = pair ? all0[sw] & all0[sw + wordsA] : 0;
                anyWord |= compactEven(a | (a >> 1)) << (32 * half);
                allWord |= compactEven(b & (b >> 1)) << (32 * half);
              }
              anyL[size_t(y) * words + w] = anyWord;
              allL[size_t(y) * words + w] = allWord;
            }
          }
          anyL[size_t(words) * L.h] = allL[size_t(words) * L.h] = 0;
          any = anyL, all = allL;
        }
        // Tiles: byte r of a tile is row 8 ty + r, bits 8 tx .. 8 tx + 7;
        // word w of 8 rows holds 8 tiles (an 8 x 8 byte transpose).
        const int perTile = l == 0 ? 1 : 2;
        for (int ty = 0; ty < L.tilesY; ++ty)
          for (int w = 0; w < words; ++w) {
            uint64_t rowsAny[8], rowsAll[8];
            for (int r = 0; r < 8; ++r) {
              const bool in = 8 * ty + r < L.h;
              const size_t at = size_t(8 * ty + r) * words + w;
              rowsAny[r] = in ? any[at] : 0;
              rowsAll[r] = in ? all[at] : 0;
            }
            transposeBytes8(rowsAny);
            if (l > 0) transposeBytes8(rowsAll);
            uint64_t* t = store + L.offset + (size_t(ty) * L.tilesX + 8 * w) * perTile;
            for (int c = 0; c < 8 && 8 * w + c < L.tilesX; ++c) {
              t[c * perTile] = rowsAny[c];
              if (l > 0) t[c * perTile + 1] = rowsAll[c];
            }
          }
      }
    }
  }
}

void SilhouetteViews::FreeDeleter::operator()(void* p) const { std::free(p); }

namespace {

// Rows [a, b] of a tile (bytes), and columns [a, b] of every row.
inline uint64_t tileRows(int a, int b) { return (~uint64_t(0) >> (8 * (7 - b))) & (~uint64_t(0) << (8 * a)); }
inline uint64_t tileColumns(int a, int b) {
  return uint64_t((0xffu >> (7 - b)) & (0xffu << a) & 0xffu) * 0x0101010101010101ull;
}
// The part of cells [c0, c1] x [r0, r1] in tile (tx, ty); 0 when none.
inline uint64_t tileMask(int c0, int c1, int r0, int r1, int tx, int ty) {
  const int a = std::max(c0 - 8 * tx, 0), b = std::min(c1 - 8 * tx, 7);
  const int e = std::max(r0 - 8 * ty, 0), f = std::min(r1 - 8 * ty, 7);
  if (a > b || e > f) return 0;
  return tileColumns(a, b) & tileRows(e, f);
}

}  // namespace

Coverage SilhouetteViews::rectCoverage(size_t v, const PixelRect& r, bool exact) const {
  const Pyramid& p = pyramids_[v];
  const PixelRect& b = p.bounds;
  if (b.empty() || r.empty()) return Coverage::Outside;
  // Relative to the bounds, clipped to them (they lie in the frame, and
  // pixels outside them are outside).
  const int x0 = std::max(r.x0, b.x0) - b.x0, x1 = std::min(r.x1, b.x1) - b.x0;
  const int y0 = std::max(r.y0, b.y0) - b.y0, y1 = std::min(r.y1, b.y1) - b.y0;
  if (x0 > x1 || y0 > y1) return Coverage::Outside;
  const bool within = r.x0 >= b.x0 && r.x1 <= b.x1 && r.y0 >= b.y0 && r.y1 <= b.y1;
  // Start where the rectangle covers at most 16 cells a side (at most 3 x 3
  // tiles), then refine only while the cells on its border leave the answer open.
  int l = 0;
  while (l + 1 < p.levels && std::max((y1 >> l) - (y0 >> l), (x1 >> l) - (x0 >> l)) >= 16) ++l;
  if (l == 0) {
    // Pixels: every cell the rectangle touches is wholly inside it, and a
    // tile is one word; one pass decides.
    const Pyramid::Level& L = p.level[0];
    uint64_t any = 0, notAll = 0;
    for (int ty = y0 >> 3; ty <= (y1 >> 3); ++ty) {
      const uint64_t* t = storage_.get() + L.offset + size_t(ty) * L.tilesX + (x0 >> 3);
      const uint64_t rows = tileRows(std::max(y0 - 8 * ty, 0), std::min(y1 - 8 * ty, 7));
      for (int tx = x0 >> 3; tx <= (x1 >> 3); ++tx, ++t) {
        const uint64_t cover = tileColumns(std::max(x0 - 8 * tx, 0), std::min(x1 - 8 * tx, 7)) & rows;
        any |= *t & cover;
        notAll |= ~*t & cover;
      }
    }
    if (!any) return Coverage::Outside;
    return within && !notAll ? Coverage::Inside : Coverage::Mixed;
  }
  for (;; --l) {
    const Pyramid::Level& L = p.level[l];
    const int cx0 = x0 >> l, cx1 = x1 >> l, cy0 = y0 >> l, cy1 = y1 >> l;
    // Cells wholly inside the rectangle.
    const int step = (1 << l) - 1;
    const int ix0 = (x0 + step) >> l, ix1 = ((x1 + 1) >> l) - 1, iy0 = (y0 + step) >> l, iy1 = ((y1 + 1) >> l) - 1;
    const int perTile = l == 0 ? 1 : 2;
    uint64_t coverAny = 0, coverNotAll = 0, innerAny = 0, innerNotAll = 0;
    for (int ty = cy0 >> 3; ty <= (cy1 >> 3); ++ty) {
      const uint64_t* t = storage_.get() + L.offset + (size_t(ty) * L.tilesX + (cx0 >> 3)) * perTile;
      for (int tx = cx0 >> 3; tx <= (cx1 >> 3); ++tx, t += perTile) {
        const uint64_t cover = tileMask(cx0, cx1, cy0, cy1, tx, ty);
        const uint64_t inner = ix0 <= ix1 && iy0 <= iy1 ? tileMask(ix0, ix1, iy0, iy1, tx, ty) : 0;
        const uint64_t a = t[0], c = t[perTile - 1];
        coverAny |= a & cover;
        coverNotAll |= ~c & cover;
        innerAny |= a & inner;
        innerNotAll |= ~c & inner;
      }
      // An inside pixel and an outside one in the rectangle: mixed for sure.
      if (innerAny && (!within || innerNotAll)) return Coverage::Mixed;
    }
    if (!coverAny) return Coverage::Outside;
    if (within && !coverNotAll) return Coverage::Inside;
    if (l == 0) return Coverage::Mixed;  // not reached: level 0 always decides
    if (!exact && ((y1 >> (l - 1)) - (y0 >> (l - 1))) >= 32) return Coverage::Mixed;
  }
}

uint64_t SilhouetteViews::insideBatch(size_t v, const double* X, const double* Y, const double* Z,
                                      uint64_t lanes) const {
  if (projections_[v].distorted) {
    uint64_t mask = 0;
    for (uint64_t l = lanes; l; l &= l - 1) {
      const int n = __builtin_ctzll(l);
      mask |= uint64_t(inside(v, Eigen::Vector3d(X[n], Y[n], Z[n]))) << n;
    }
    return mask;
  }
  if (!lanes) return 0;
#if defined(DOME_INSIDE_BATCH_AVX512)
  if (avx512::hasAvx512()) return avx512::insideBatchAvx512(projections_[v].P, maskBits(v), X, Y, Z, lanes);
#endif
  return insideBatchVectorised(v, X, Y, Z, lanes);
}

uint64_t SilhouetteViews::insideBlock(size_t v, const double* xs, const double* ys, const double* zs,
                                      uint64_t lanes) const {
  if (!lanes) return 0;
#if defined(DOME_INSIDE_BATCH_AVX512)
  if (!projections_[v].distorted && avx512::hasAvx512())
    return avx512::insideBlockAvx512(projections_[v].P, maskBits(v), xs, ys, zs, lanes);
#endif
  double X[64], Y[64], Z[64];
  for (int n = 0; n < 64; ++n) X[n] = xs[n & 3], Y[n] = ys[(n >> 2) & 3], Z[n] = zs[n >> 4];
  return insideBatch(v, X, Y, Z, lanes);
}

// The undistorted case without AVX-512: inside()'s very expressions, in the
// same order, over arrays so that the compiler vectorises them (IEEE +, *, /
// give the same bits in a vector lane as in a scalar register).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
__attribute__((target_clones("avx2", "default")))
#endif
uint64_t SilhouetteViews::insideBatchVectorised(size_t v, const double* X, const double* Y, const double* Z,
                                                uint64_t lanes) const {
  const double* P = projections_[v].P;
  double u[64], w[64];
  int ix[64], iy[64];
  // Lanes up to the highest one asked for, in whole vectors of 8 (a trip
  // count that is a multiple of the vector width vectorises fully).
  const int count = ((64 - __builtin_clzll(lanes)) + 7) & ~7;
  for (int n = 0; n < count; ++n) {
    const double z = P[8] * X[n] + P[9] * Y[n] + P[10] * Z[n] + P[11];
    const double a = P[0] * X[n] + P[1] * Y[n] + P[2] * Z[n] + P[3];
    const double b = P[4] * X[n] + P[5] * Y[n] + P[6] * Z[n] + P[7];
    const double zs = z > 0 ? z : -1.0;  // behind: a negative quotient marks it (and stays finite)
    u[n] = a / zs;
    w[n] = z > 0 ? b / zs : -2e6;
  }
  for (int n = 0; n < count; ++n) {
    // ViewProjection::indexOfPixel, spelt so that it vectorises (with -fno-trapping-math).
    double cu = u[n] < -1e6 ? -1e6 : u[n], cw = w[n] < -1e6 ? -1e6 : w[n];
    cu = cu > 1e6 ? 1e6 : cu, cw = cw > 1e6 ? 1e6 : cw;
    const double yu = cu + 0.5, yw = cw + 0.5;
    const int tu = int(yu), tw = int(yw);
    const double fu = double(tu), fw = double(tw);
    ix[n] = tu - int(fu > yu);
    iy[n] = tw - int(fw > yw);
  }
  // Word and bit of each pixel in the view's bit mask (0 where outside the
  // mask's bounds, and so outside: behind the camera, iy = -1e6).
  const MaskBits m = maskBits(v);
  const unsigned bw = unsigned(m.x1 - m.x0), bh = unsigned(m.y1 - m.y0);
  uint32_t word[64], shift[64], ok[64];
  for (int n = 0; n < count; ++n) {
    const unsigned x = unsigned(ix[n] - m.x0), y = unsigned(iy[n] - m.y0);
    ok[n] = unsigned(x <= bw) & unsigned(y <= bh);
    word[n] = ((y >> 3) * unsigned(m.tilesX) + (x >> 3)) & (0u - ok[n]);
    shift[n] = ((y & 7) << 3) | (x & 7);
  }
  uint64_t mask = 0;
  if (m.x1 < m.x0) return 0;  // an empty mask
  // The look-ups, scalar: only for the lanes asked for.
  for (uint64_t l = lanes; l; l &= l - 1) {
    const int n = __builtin_ctzll(l);
    mask |= ((m.bits[word[n]] >> shift[n]) & ok[n]) << n;
  }
  return mask;
}

Coverage SilhouetteViews::classifyCenters(size_t v, const Eigen::AlignedBox3d& box) const {
  double c[3], s[3];
  boxCenterAndHalfExtent(box, c, s);
  return classifyCenters(v, c, s);
}

void SilhouetteViews::classifyCentersBatch(size_t v, const double* const c[3], const double* const s[3],
                                           const uint16_t* idx, size_t count, Coverage* out) const {
  size_t n = 0;
#if defined(DOME_INSIDE_BATCH_AVX512)
  if (!projections_[v].distorted && avx512::hasAvx512())
    for (; n < count; n += 64) {
      const int m = int(std::min<size_t>(64, count - n));
      alignas(32) int32_t x0[64], y0[64], x1[64], y1[64];
      uint8_t state[64];
      avx512::boundRectsAvx512(projections_[v].P, c, s, idx + n, m, kBoxMarginPx, kDepthEpsilon, x0, y0, x1, y1,
                               state);
      for (int k = 0; k < m; ++k)
        out[n + k] = state[k] == 2   ? rectCoverage(v, PixelRect{x0[k], y0[k], x1[k], y1[k]})
                     : state[k] == 0 ? Coverage::Outside
                                     : Coverage::Mixed;
    }
#endif
  for (; n < count; ++n) {
    const size_t i = idx[n];
    const double cc[3] = {c[0][i], c[1][i], c[2][i]}, ss[3] = {s[0][i], s[1][i], s[2][i]};
    out[n] = classifyCenters(v, cc, ss);
  }
}

Coverage SilhouetteViews::classifyCenters(size_t v, const double c[3], const double s[3]) const {
  PixelRect r;
  bool behind;
  if (!projections_[v].boundRect(c, s, kBoxMarginPx, r, behind)) return behind ? Coverage::Outside : Coverage::Mixed;
  return rectCoverage(v, r);
}

bool SilhouetteViews::footprintInside(size_t v, const Eigen::AlignedBox3d& voxel) const {
  PixelRect r;
  bool behind;
  if (!projections_[v].boxRect(voxel, kPointMarginPx, r, behind)) return !behind;
  return anyInside(v, r);
}

Coverage SilhouetteViews::classifyFootprints(size_t v, const Eigen::AlignedBox3d& centers,
                                             const Eigen::AlignedBox3d& cubes) const {
  PixelRect r;
  bool behind;
  // boundRect contains boxRect of every voxel of the box (the voxels' corner
  // hulls lie in the box, and its margin is twice a voxel's).
  if (projections_[v].boundRect(cubes, kBoxMarginPx, r, behind)) {
    if (rectCoverage(v, r) == Coverage::Outside) return Coverage::Outside;
  } else if (behind) {
    return Coverage::Outside;
  }
  // Every voxel's footprint contains its centre's pixel, so centres all
  // inside means every voxel is kept.
  return classifyCenters(v, centers) == Coverage::Inside ? Coverage::Inside : Coverage::Mixed;
}

}  // namespace dome::recon
