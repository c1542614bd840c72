#include "dome/btf/map_distortion.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dome::btf {

Eigen::Vector2d triangleSingularValues(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                                       const Eigen::Vector2d& uv0, const Eigen::Vector2d& uv1,
                                       const Eigen::Vector2d& uv2) {
  // Orthonormal frame of the triangle, x along p0->p1, y towards p2.
  const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
  const double l1 = e1.norm();
  const Eigen::Vector3d x = e1 / l1;
  const Eigen::Vector3d n = e1.cross(e2).normalized();
  const Eigen::Vector3d y = n.cross(x);
  Eigen::Matrix2d surface;  // columns: edges in the triangle frame
  surface << l1, e2.dot(x), 0, e2.dot(y);
  Eigen::Matrix2d plane;
  plane.col(0) = uv1 - uv0;
  plane.col(1) = uv2 - uv0;
  const Eigen::Matrix2d j = plane * surface.inverse();
  // Closed-form 2x2 SVD with signed second value.
  const double e = (j(0, 0) + j(1, 1)) / 2, f = (j(0, 0) - j(1, 1)) / 2;
  const double g = (j(1, 0) + j(0, 1)) / 2, h = (j(1, 0) - j(0, 1)) / 2;
  const double q = std::hypot(e, h), r = std::hypot(f, g);
  return {q + r, q - r};
}

void DistortionAccumulator::add(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                                const Eigen::Vector2d& uv0, const Eigen::Vector2d& uv1, const Eigen::Vector2d& uv2) {
  const double area = 0.5 * (p1 - p0).cross(p2 - p0).norm();
  if (!(area > 0)) return;
  const Eigen::Vector2d a = uv1 - uv0, b = uv2 - uv0;
  uvArea_ += 0.5 * std::abs(a.x() * b.y() - a.y() * b.x());
  const Eigen::Vector2d s = triangleSingularValues(p0, p1, p2, uv0, uv1, uv2);
  if (!(s.y() > 0)) ++flipped_;
  entries_.push_back({area, s.x(), s.y()});
}

DistortionStats DistortionAccumulator::finish(double scale) const {
  DistortionStats d;
  d.triangles = int(entries_.size());
  d.flipped = flipped_;
  d.uvArea = uvArea_;
  for (const Entry& e : entries_) d.surfaceArea += e.area;
  d.scale = scale > 0 ? scale : (d.surfaceArea > 0 ? d.uvArea / d.surfaceArea : 0);
  if (entries_.empty() || !(d.scale > 0)) return d;
  d.areaMin = std::numeric_limits<double>::infinity();
  for (const Entry& e : entries_) {
    // A flipped or collapsed triangle counts with |sigma2|; its conformal
    // ratio is infinite, which the flip count already reports.
    const double area = e.s1 * std::abs(e.s2) / d.scale;
    const double angle = std::abs(e.s2) > 0 ? e.s1 / std::abs(e.s2) : std::numeric_limits<double>::infinity();
    d.areaMean += e.area * area;
    d.areaSymmetricMean += e.area * (area > 0 ? std::max(area, 1 / area) : std::numeric_limits<double>::infinity());
    d.angleMean += e.area * angle;
    d.areaMin = std::min(d.areaMin, area);
    d.areaMax = std::max(d.areaMax, area);
    d.angleMax = std::max(d.angleMax, angle);
  }
  d.areaMean /= d.surfaceArea;
  d.areaSymmetricMean /= d.surfaceArea;
  d.angleMean /= d.surfaceArea;
  return d;
}

DistortionStats measureDistortion(const std::vector<Eigen::Vector3d>& positions,
                                  const std::vector<Eigen::Vector3i>& triangles, const std::vector<Eigen::Vector2d>& uv,
                                  double scale) {
  DistortionAccumulator acc;
  for (const Eigen::Vector3i& t : triangles)
    acc.add(positions[t[0]], positions[t[1]], positions[t[2]], uv[t[0]], uv[t[1]], uv[t[2]]);
  return acc.finish(scale);
}

}  // namespace dome::btf
