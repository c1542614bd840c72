#include "dome/render/frame.h"

#include <cmath>

namespace dome::render {

Frame Frame::fromZ(const Vec3& z) {
  // Duff et al. 2017, "Building an Orthonormal Basis, Revisited".
  float sign = std::copysign(1.f, z.z());
  float a = -1 / (sign + z.z());
  float b = z.x() * z.y() * a;
  Frame f;
  f.z = z;
  f.x = Vec3(1 + sign * z.x() * z.x() * a, sign * b, -sign * z.x());
  f.y = z.cross(f.x);
  return f;
}

Frame shadingFrame(const Vec3& normal, const Vec3& tangent) {
  Vec3 x = tangent - normal * normal.dot(tangent);
  float len2 = x.squaredNorm();
  if (!(len2 > 1e-12f * std::max(1e-30f, tangent.squaredNorm())) || !std::isfinite(len2)) return Frame::fromZ(normal);
  Frame f;
  f.z = normal;
  f.x = x / std::sqrt(len2);
  f.y = normal.cross(f.x);
  return f;
}

}  // namespace dome::render
