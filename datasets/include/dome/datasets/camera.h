// The camera model of the capture format: OpenCV pinhole with distortion
// [k1, k2, p1, p2, k3], world-to-camera R, t, pixel centres at integers
// (the top-left pixel's centre is (0, 0)). All camera math lives here.
#pragma once
#include <Eigen/Core>
#include <array>
#include <optional>

namespace dome {

struct Camera {
  int id = 0;
  int width = 0, height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1, k2, p1, p2, k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world to camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // world to camera
  std::optional<int> flash;                          // id of the light on this camera

  bool hasDistortion() const;
  Eigen::Vector3d center() const;           // camera centre in world coordinates
  Eigen::Vector3d viewDirection() const;    // world direction of the optical axis (+z_cam)
};

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit length
};

// Normalised image coordinates (x/z, y/z) to distorted ones, and back by
// fixed-point iteration (converges for the moderate distortion of real lenses).
Eigen::Vector2d distortNormalized(const Camera& camera, const Eigen::Vector2d& undistorted);
Eigen::Vector2d undistortNormalized(const Camera& camera, const Eigen::Vector2d& distorted);

Eigen::Vector3d cameraFromWorld(const Camera& camera, const Eigen::Vector3d& world);
Eigen::Vector3d worldFromCamera(const Camera& camera, const Eigen::Vector3d& cam);

// Pixel of a camera-space point with z > 0 (distortion applied).
Eigen::Vector2d pixelFromCamera(const Camera& camera, const Eigen::Vector3d& cam);
// Pixel of a world point, or nothing when the point is not in front of the camera.
std::optional<Eigen::Vector2d> projectToPixel(const Camera& camera, const Eigen::Vector3d& world);
// Camera-space point at depth z (along +z_cam) seen at a pixel (distortion removed).
Eigen::Vector3d cameraFromPixel(const Camera& camera, const Eigen::Vector2d& pixel, double depth);
// World ray from the camera centre through a pixel.
Ray worldRayFromPixel(const Camera& camera, const Eigen::Vector2d& pixel);

// A rotation matrix within tolerance: orthonormal, determinant +1.
bool isRotation(const Eigen::Matrix3d& R, double tolerance = 1e-4);

// World-to-camera rotation of a camera at `eye` looking at `target`, with the
// image's up (-y_cam) as close to `up` as possible.
Eigen::Matrix3d lookAtRotation(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up);

}  // namespace dome
