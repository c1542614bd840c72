// Distortion of a piecewise-linear map from a triangulated surface to the
// plane, from the singular values sigma1 >= sigma2 of each triangle's 2x2
// Jacobian (uv per unit surface length). Area distortion is sigma1 * sigma2
// divided by the map's global scale (total uv area over total surface area),
// so a map that is a uniform scaling reads 1 everywhere; angle distortion is
// the conformal ratio sigma1 / sigma2 (1 for a conformal map).
#pragma once
#include <Eigen/Core>

#include <vector>

namespace dome::btf {

// Singular values (sigma1, sigma2) of the map of one triangle; sigma2 < 0
// when the triangle is flipped (its uv orientation is reversed).
Eigen::Vector2d triangleSingularValues(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                                       const Eigen::Vector2d& uv0, const Eigen::Vector2d& uv1,
                                       const Eigen::Vector2d& uv2);

struct DistortionStats {
  int triangles = 0;
  int flipped = 0;            // uv orientation reversed, or degenerate in uv
  double surfaceArea = 0;     // sum of triangle areas
  double uvArea = 0;          // sum of unsigned uv areas
  double scale = 0;           // uv area per surface area used to normalise
  double areaMean = 0;        // area-weighted mean of sigma1 sigma2 / scale
  double areaMin = 0, areaMax = 0;
  double areaSymmetricMean = 0;  // area-weighted mean of max(a, 1/a), a = sigma1 sigma2 / scale
  double angleMean = 0;       // area-weighted mean of sigma1 / sigma2
  double angleMax = 0;
};

// Accumulates per-triangle distortion; scale <= 0 uses the map's own
// uvArea / surfaceArea. Degenerate surface triangles are skipped.
class DistortionAccumulator {
 public:
  void add(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector2d& uv0,
           const Eigen::Vector2d& uv1, const Eigen::Vector2d& uv2);
  DistortionStats finish(double scale = 0) const;

 private:
  struct Entry {
    double area, s1, s2;
  };
  std::vector<Entry> entries_;
  double uvArea_ = 0;
  int flipped_ = 0;
};

// Distortion of the map uv (one per vertex) of the triangles over positions.
DistortionStats measureDistortion(const std::vector<Eigen::Vector3d>& positions,
                                  const std::vector<Eigen::Vector3i>& triangles, const std::vector<Eigen::Vector2d>& uv,
                                  double scale = 0);

}  // namespace dome::btf
