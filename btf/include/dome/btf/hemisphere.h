// Interpolation over the hemisphere of a direction layout. The layout is
// triangulated by the convex hull of its unit vectors, which is their
// spherical Delaunay triangulation (its vertices are on the sphere); the
// south pole is added as a closure vertex so the triangles cover every
// direction down to the horizon. Weights are the barycentric coordinates of
// the query ray's hit on the flat triangle, so they are exact at sample
// directions and continuous across edges; the closure vertex's weight is
// dropped and the rest renormalised, so below the last ring the values of
// the two nearest boundary samples are blended (constant towards the
// horizon). Directions below the horizon are clamped onto it.
//
// Light directions use lightWeights(): the stored quantity carries
// cos(theta_l) (btf.h), which a blend of samples up to 15 degrees apart
// underestimates (cos is concave) and which the constant continuation below
// the last ring keeps far from zero at the horizon (3x too bright at 85
// degrees under the Bonn layout's 75-degree ring). So f_r = rho / cos is
// interpolated and the query's cosine applied: each weight is scaled by
// cos(theta) / cos(theta_sample). A Lambert surface is then exact at every
// light direction, and values fall to zero at the horizon.
#pragma once
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <cstdint>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dome::btf {

namespace detail {
// max(x, 0) and min(max(x, lo), hi) without a branch (compilers turn the
// plain selects into branches, which random directions mispredict); NaN
// goes to 0 and lo.
inline float maxZero(float x) {
#if defined(__SSE2__)
  return _mm_cvtss_f32(_mm_max_ss(_mm_set_ss(x), _mm_setzero_ps()));
#else
  return x > 0 ? x : 0.0f;
#endif
}
inline float clampTo(float x, float lo, float hi) {
#if defined(__SSE2__)
  return _mm_cvtss_f32(_mm_min_ss(_mm_max_ss(_mm_set_ss(x), _mm_set_ss(lo)), _mm_set_ss(hi)));
#else
  return x > lo ? (x < hi ? x : hi) : lo;
#endif
}
}  // namespace detail

// Parabolic coordinates of a direction (x, y) / (1 + z): the hemisphere maps
// to the unit disk, as the Bonn tools use to lay out directions.
inline Eigen::Vector2f parabolicFromDirection(const Eigen::Vector3f& w) {
  return Eigen::Vector2f(w.x(), w.y()) / (1.0f + w.z());
}
Eigen::Vector3f directionFromParabolic(const Eigen::Vector2f& p);

struct DirectionWeights {
  std::array<int, 3> index{0, 0, 0};       // into the layout
  std::array<float, 3> weight{1, 0, 0};    // non-negative, sum 1 (lightWeights: see there)
};

class HemisphereTriangulation {
 public:
  HemisphereTriangulation() = default;
  // Throws std::invalid_argument when the directions repeat, lie below the
  // horizon or do not surround the normal (the hull must contain the origin),
  // or when there are so many that the faces do not fit 15-bit cell entries
  // (over about 16000 directions).
  explicit HemisphereTriangulation(const std::vector<Eigen::Vector3f>& directions);
  DirectionWeights weights(const Eigen::Vector3f& direction) const { return normalised(lookup<false>(direction)); }
  // Weights for a light direction of f_r cos(theta_l) (see above); they sum
  // to cos(theta) times the blend of 1 / cos(theta_sample), not to 1.
  DirectionWeights lightWeights(const Eigen::Vector3f& direction) const { return normalised(lookup<true>(direction)); }
  // The same before the common factor: weights() (Light false) and
  // lightWeights() (Light true) are weight x scale. A caller that blends
  // linearly applies the scale to its result instead, so that the division
  // is off the path from the direction to the sample indices.
  struct ScaledWeights {
    DirectionWeights weights;
    float scale;
  };
  template <bool Light>
  ScaledWeights lookup(const Eigen::Vector3f& direction) const;
  size_t directionCount() const { return points_.size() - 1; }
  // Hull triangles (outward); index directionCount() is the closure vertex.
  const std::vector<std::array<int, 3>>& triangles() const { return faces_; }
  // Fraction of the point-location cells inside the unit disk that one face
  // covers (their lookups need no inside test).
  double coveredCellFraction() const;
  // Fraction of those cells whose lookup tests one face only: covered cells
  // and cells where the direction falls in the cell's listed first face
  // (estimated over a grid of directions per cell, so an expectation for
  // uniformly spread queries); and the same for the first or second face
  // (the rest search the cell's list).
  double firstFaceFraction() const;
  double secondFaceFraction() const;

  // Everything one lookup reads about a face, in one 64-byte line: the
  // cone-coordinate matrix M (column-major, float: cone coordinate k of w is
  // m[k] x + m[k + 3] y + m[k + 6] z, so each column loads as one vector),
  // the layout indices (-1: the closure vertex, whose weight is dropped) and
  // per slot the light scale s: s > 0 multiplies the light weight by
  // cos(theta) s (s = 1 / cos(theta_sample); the closure vertex has s = 1,
  // unused), s < 0 marks a sample within 3 degrees of the horizon (light
  // weight kept as is). Encoded so that a lookup needs no data-dependent
  // branch for the Bonn layouts.
  struct alignas(64) FaceRecord {
    float m[9];
    int32_t index[3];
    float scale[3];
    int32_t unused;
  };
  static constexpr int kGrid = 128;  // the point-location grid is kGrid x kGrid cells
  // The point-location tables, for a vectorised lookup (the LPCA decode's,
  // lpca_decode_fused.cpp), which must find what lookup() finds: per cell
  // (row-major over the grid described at Tables) the first face in bits
  // 0-14, bit 15 set when it covers the cell, the second face in bits 16-31.
  struct LocationTables {
    const uint32_t* cell;
    const FaceRecord* faces;
  };
  LocationTables locationTables() const { return {tables_->cell.data(), tables_->faces.data()}; }

 private:
  // The tables a lookup reads, shared by copies (an evaluator whose light and
  // view layouts are the same direction set keeps one copy in the caches).
  struct Tables {
    std::vector<FaceRecord> faces;
    // Point location without a walk: a G x G grid over the rotated
    // octahedral square (u, v) = (x + y, x - y) / (|x| + |y| + z), which the
    // hemisphere fills exactly and which needs no square root, holds per
    // cell 16 bits: the face most of the cell's directions fall in, and in
    // bit 15 whether that face covers the whole cell (no inside test
    // needed), and in bits 16-31 the face the most of the others fall in
    // (tested when the first fails). Built from a conservative test on the
    // face's three edge planes that is exact over a cell (hemisphere.cpp).
    std::vector<uint32_t> cell;
    // Read only when neither face holds the direction: per cell an offset
    // into list, which holds every face that can meet the cell, ended by -1.
    std::vector<int32_t> listStart;
    std::vector<int32_t> list;
  };

  static DirectionWeights normalised(const ScaledWeights& s) {
    DirectionWeights out = s.weights;
    for (float& w : out.weight) w *= s.scale;
    return out;
  }
  // The rare path: the first face does not hold w (or rounding put w on no
  // face at all); returns the face and w's cone coordinates on it.
  int locateSlow(const Eigen::Vector3f& w, float length, int cellIndex, float coords[3]) const;
  int walk(int face, const Eigen::Vector3d& w, Eigen::Vector3d& coords) const;
  void buildCells();
  std::vector<Eigen::Vector3d> points_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<std::array<int, 3>> neighbours_;  // across the edge opposite each vertex
  std::vector<Eigen::Matrix3d> inverse_;        // cone coordinates of a ray per face
  std::shared_ptr<const Tables> tables_;
  double coveredFraction_ = 0, firstFaceFraction_ = 0, secondFaceFraction_ = 0;
};

template <bool Light>
inline HemisphereTriangulation::ScaledWeights HemisphereTriangulation::lookup(const Eigen::Vector3f& direction) const {
  // Cone coordinates scale with |w| and the weights are normalised, so w need
  // not be unit; below the horizon it is clamped onto it.
  float x = direction.x(), y = direction.y(), z = detail::maxZero(direction.z());
  float length = std::abs(x) + std::abs(y) + z;  // L1: no square root on the way to the cell
  if (__builtin_expect(!(length > 0) || !(length < 1e30f), 0)) x = 0, y = 0, z = 1, length = 1;  // the normal
  const float r = 1 / length, half = 0.5f * kGrid;
  const int gx = int(detail::clampTo(((x + y) * r + 1) * half, 0.0f, kGrid - 0.5f));
  const int gy = int(detail::clampTo(((x - y) * r + 1) * half, 0.0f, kGrid - 0.5f));
  const int cellIndex = gy * kGrid + gx;
  const Tables& t = *tables_;
  const uint32_t entry = t.cell[size_t(cellIndex)];
  int face = entry & 0x7fff;
  const FaceRecord* f = &t.faces[size_t(face)];
  float c[3];
  for (int k = 0; k < 3; ++k) c[k] = f->m[k] * x + f->m[k + 3] * y + f->m[k + 6] * z;
  // Covered cells need no test; otherwise w may lie a rounding error outside
  // (the weights are clamped, so that is continuous) but not more. One
  // branch, almost always taken the same way (a branch on the covered bit
  // alone would be mispredicted for random directions).
  const bool holds = (entry & 0x8000) | (std::min(c[0], std::min(c[1], c[2])) >= -1e-6f * length);
  if (__builtin_expect(!holds, 0)) {
    // The cell's second face, then (rarely) every face that can meet it.
    const FaceRecord* second = &t.faces[size_t(entry >> 16)];
    float c2[3];
    for (int k = 0; k < 3; ++k) c2[k] = second->m[k] * x + second->m[k + 3] * y + second->m[k + 6] * z;
    if (std::min(c2[0], std::min(c2[1], c2[2])) >= -1e-6f * length) {
      f = second;
      for (int k = 0; k < 3; ++k) c[k] = c2[k];
    } else {
      face = locateSlow(Eigen::Vector3f(x, y, z), length, cellIndex, c);
      f = &t.faces[size_t(face)];
    }
  }
  ScaledWeights out;
  float sum = 0;
  for (int k = 0; k < 3; ++k) {
    const int32_t index = f->index[k], closure = index >> 31;  // -1 for the closure vertex, else 0
    c[k] = detail::maxZero(c[k]) * float(1 + closure);             // whose weight is dropped
    sum += c[k];
    out.weights.index[size_t(k)] = index & ~closure;
  }
  if (__builtin_expect(!(sum > 0), 0)) {  // only the closure vertex: not above the horizon; keep a valid answer
    for (int k = 0; k < 3; ++k)
      if (f->index[k] >= 0) {
        out.weights.index = {f->index[k], f->index[k], f->index[k]};
        const float cosTheta = z / std::sqrt(x * x + y * y + z * z);
        out.weights.weight = {Light && f->scale[k] > 0 ? cosTheta * f->scale[k] : 1.0f, 0, 0};
        break;
      }
    out.scale = 1;
    return out;
  }
  if (Light) {
    // f_r is blended: each sample's weight times cos(theta) / cos(theta_sample)
    // (s = 1 / cos(theta_sample)); s < 0: blended as stored.
    const float cosTheta = z / std::sqrt(x * x + y * y + z * z);
    for (int k = 0; k < 3; ++k) {
      const float s = f->scale[k];
      out.weights.weight[size_t(k)] = c[k] * (s > 0 ? cosTheta * s : 1.0f);
    }
    out.scale = 1 / sum;
  } else {
    for (int k = 0; k < 3; ++k) out.weights.weight[size_t(k)] = c[k];
    out.scale = 1 / sum;
  }
  return out;
}

}  // namespace dome::btf
