// Orthonormal frames: the local shading frame materials are evaluated in
// (z = shading normal, x = tangent following the texture's u axis).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dome::render {

using Vec2 = Eigen::Vector2f;
using Vec3 = Eigen::Vector3f;
using RGB = Eigen::Array3f;  // linear RGB radiance or reflectance

struct Frame {
  Vec3 x = Vec3::UnitX(), y = Vec3::UnitY(), z = Vec3::UnitZ();

  Vec3 toLocal(const Vec3& world) const { return {x.dot(world), y.dot(world), z.dot(world)}; }
  Vec3 fromLocal(const Vec3& local) const { return x * local.x() + y * local.y() + z * local.z(); }
  // Any right-handed frame around a unit z (Duff et al. 2017, branchless).
  static Frame fromZ(const Vec3& z);
};

// Shading frame from a unit normal and a tangent (dp/du): x is the tangent
// made orthogonal to n (Gram-Schmidt), y = n x x. A degenerate tangent
// (zero, or parallel to n) falls back to Frame::fromZ(n).
Frame shadingFrame(const Vec3& normal, const Vec3& tangent);

inline float luminance(const RGB& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

}  // namespace dome::render
