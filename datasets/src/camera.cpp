#include "dome/datasets/camera.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

namespace dome {

bool Camera::hasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

Eigen::Vector3d Camera::center() const { return -R.transpose() * t; }
Eigen::Vector3d Camera::viewDirection() const { return R.row(2).transpose(); }

Eigen::Vector2d distortNormalized(const Camera& c, const Eigen::Vector2d& p) {
  if (!c.hasDistortion()) return p;
  const auto& d = c.distortion;  // k1, k2, p1, p2, k3
  double x = p.x(), y = p.y();
  double r2 = x * x + y * y;
  double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {xd, yd};
}

Eigen::Vector2d undistortNormalized(const Camera& c, const Eigen::Vector2d& distorted) {
  if (!c.hasDistortion()) return distorted;
  // Newton's method on distort(p) = distorted, started at the distorted point;
  // the Jacobian is taken by central differences (cheap: a 2x2 system).
  Eigen::Vector2d p = distorted;
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Vector2d residual = distortNormalized(c, p) - distorted;
    if (residual.squaredNorm() < 1e-30) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (distortNormalized(c, p + Eigen::Vector2d(h, 0)) - distortNormalized(c, p - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (distortNormalized(c, p + Eigen::Vector2d(0, h)) - distortNormalized(c, p - Eigen::Vector2d(0, h))) / (2 * h);
    p -= J.inverse() * residual;
  }
  return p;
}

Eigen::Vector3d cameraFromWorld(const Camera& c, const Eigen::Vector3d& world) { return c.R * world + c.t; }
Eigen::Vector3d worldFromCamera(const Camera& c, const Eigen::Vector3d& cam) {
  return c.R.transpose() * (cam - c.t);
}

Eigen::Vector2d pixelFromCamera(const Camera& c, const Eigen::Vector3d& cam) {
  Eigen::Vector2d normalized = distortNormalized(c, Eigen::Vector2d(cam.x() / cam.z(), cam.y() / cam.z()));
  Eigen::Vector3d pixel = c.K * Eigen::Vector3d(normalized.x(), normalized.y(), 1.0);
  return pixel.head<2>() / pixel.z();
}

std::optional<Eigen::Vector2d> projectToPixel(const Camera& c, const Eigen::Vector3d& world) {
  Eigen::Vector3d cam = cameraFromWorld(c, world);
  if (cam.z() <= 0) return std::nullopt;
  return pixelFromCamera(c, cam);
}

Eigen::Vector3d cameraFromPixel(const Camera& c, const Eigen::Vector2d& pixel, double depth) {
  Eigen::Vector3d normalized = c.K.inverse() * Eigen::Vector3d(pixel.x(), pixel.y(), 1.0);
  Eigen::Vector2d undistorted = undistortNormalized(c, normalized.head<2>() / normalized.z());
  return Eigen::Vector3d(undistorted.x(), undistorted.y(), 1.0) * depth;
}

Ray worldRayFromPixel(const Camera& c, const Eigen::Vector2d& pixel) {
  Eigen::Vector3d cam = cameraFromPixel(c, pixel, 1.0);
  return {c.center(), (c.R.transpose() * cam).normalized()};
}

bool isRotation(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) return false;
  double orthogonality = (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d lookAtRotation(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up) {
  Eigen::Vector3d forward = (target - eye).normalized();
  Eigen::Vector3d upHint = up.normalized();
  if (std::abs(forward.dot(upHint)) > 0.999999) {
    // Looking along `up`: fall back to world +y, then +x.
    upHint = std::abs(forward.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  }
  Eigen::Vector3d down = -(upHint - upHint.dot(forward) * forward).normalized();
  Eigen::Vector3d right = down.cross(forward);
  Eigen::Matrix3d R;
  R.row(0) = right.transpose();
  R.row(1) = down.transpose();
  R.row(2) = forward.transpose();
  return R;
}

}  // namespace dome
