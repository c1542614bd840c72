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

#include <array>
#include <cstdint>
#include <vector>

namespace dome::btf {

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
  // horizon or do not surround the normal (the hull must contain the origin).
  explicit HemisphereTriangulation(const std::vector<Eigen::Vector3f>& directions);
  DirectionWeights weights(const Eigen::Vector3f& direction) const;
  // Weights for a light direction of f_r cos(theta_l) (see above); they sum
  // to cos(theta) times the blend of 1 / cos(theta_sample), not to 1.
  DirectionWeights lightWeights(const Eigen::Vector3f& direction) const;
  size_t directionCount() const { return points_.size() - 1; }
  // Hull triangles (outward); index directionCount() is the closure vertex.
  const std::vector<std::array<int, 3>>& triangles() const { return faces_; }
  // Fraction of the point-location cells inside the unit disk that one face
  // covers (their lookups need no inside test).
  double coveredCellFraction() const;

 private:
  int locate(const Eigen::Vector3d& w, Eigen::Vector3d& coords) const;
  int walk(int face, const Eigen::Vector3d& w, Eigen::Vector3d& coords) const;
  void buildCells();
  bool inside(int face, const Eigen::Vector3d& w, Eigen::Vector3d& coords) const;
  std::vector<Eigen::Vector3d> points_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<std::array<int, 3>> neighbours_;  // across the edge opposite each vertex
  std::vector<Eigen::Matrix3d> inverse_;        // cone coordinates of a ray per face
  // What a lookup reads per face, in one place: the cone-coordinate matrix
  // (row-major), the layout indices (closure vertex: index 0) and which slot,
  // if any, is the closure vertex (its weight is dropped).
  struct FaceData {
    double m[9];
    int32_t index[3];
    int32_t closureSlot;  // 0..2, or -1
  };
  std::vector<FaceData> faceData_;
  // Point location without a walk: a G x G grid over the parabolic square
  // [-1, 1]^2 holds per cell either the one face that covers the whole cell
  // (cell_ >= 0: no inside test needed) or, as -(1 + offset), a list in
  // cellFaces_ (ended by -1) of every face that can meet the cell, from a
  // conservative test on the face's three edge planes that is exact over a
  // square (hemisphere.cpp). The walk remains only as a guard for rounding.
  static constexpr int kGrid = 128;
  std::vector<int32_t> cell_;
  std::vector<int32_t> cellFaces_;
};

}  // namespace dome::btf
