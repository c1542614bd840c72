#include "dome/datasets/camera.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dome/datasets/random.h"

using namespace dome;

namespace {

Camera makeCamera(bool distorted) {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.K << 1200, 0, 319.5, 0, 1180, 239.5, 0, 0, 1;
  if (distorted) c.distortion = {-0.21, 0.08, 0.0012, -0.0007, -0.012};
  c.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.t = Eigen::Vector3d(0.1, -0.2, 1.5);
  return c;
}

}  // namespace

TEST(Camera, CentreAndViewDirection) {
  Camera c = makeCamera(false);
  EXPECT_NEAR((cameraFromWorld(c, c.center())).norm(), 0.0, 1e-12);
  Eigen::Vector3d ahead = worldFromCamera(c, Eigen::Vector3d(0, 0, 2));
  EXPECT_NEAR(((ahead - c.center()) / 2.0 - c.viewDirection()).norm(), 0.0, 1e-12);
}

TEST(Camera, PrincipalPointIsPixelCentreConvention) {
  // A point on the optical axis lands on (cx, cy); with cx = (w-1)/2 that is the image centre.
  Camera c = makeCamera(false);
  Eigen::Vector2d p = pixelFromCamera(c, Eigen::Vector3d(0, 0, 3));
  EXPECT_DOUBLE_EQ(p.x(), 319.5);
  EXPECT_DOUBLE_EQ(p.y(), 239.5);
  // +x right, +y down.
  EXPECT_GT(pixelFromCamera(c, Eigen::Vector3d(0.1, 0, 1)).x(), 319.5);
  EXPECT_GT(pixelFromCamera(c, Eigen::Vector3d(0, 0.1, 1)).y(), 239.5);
}

TEST(Camera, ProjectUnprojectRoundTrip) {
  for (bool distorted : {false, true}) {
    Camera c = makeCamera(distorted);
    Rng rng(7);
    for (int i = 0; i < 2000; ++i) {
      Eigen::Vector2d pixel(rng.uniformDouble() * 640 - 0.5, rng.uniformDouble() * 480 - 0.5);
      double depth = 0.5 + 3 * rng.uniformDouble();
      Eigen::Vector3d world = worldFromCamera(c, cameraFromPixel(c, pixel, depth));
      auto back = projectToPixel(c, world);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT((*back - pixel).norm(), 1e-6) << "distorted=" << distorted << " pixel " << pixel.transpose();
    }
  }
}

TEST(Camera, DistortionRoundTripInNormalisedCoordinates) {
  Camera c = makeCamera(true);
  Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector2d p(rng.uniformDouble() * 0.6 - 0.3, rng.uniformDouble() * 0.44 - 0.22);
    Eigen::Vector2d back = undistortNormalized(c, distortNormalized(c, p));
    // 1e-6 px at f = 1200 is 8e-10 in normalised units.
    EXPECT_LT((back - p).norm() * 1200, 1e-6);
  }
}

TEST(Camera, DistortionMatchesOpenCvFormula) {
  // Independent evaluation of OpenCV's model at one point.
  Camera c = makeCamera(true);
  double x = 0.2, y = -0.1, r2 = x * x + y * y;
  const auto& d = c.distortion;
  double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  Eigen::Vector2d expected(x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
                           y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y);
  EXPECT_LT((distortNormalized(c, {x, y}) - expected).norm(), 1e-15);
}

TEST(Camera, PointsBehindTheCameraDoNotProject) {
  Camera c = makeCamera(false);
  EXPECT_FALSE(projectToPixel(c, worldFromCamera(c, Eigen::Vector3d(0, 0, -1))).has_value());
}

TEST(Camera, RayThroughPixelHitsTheUnprojectedPoint) {
  Camera c = makeCamera(true);
  Eigen::Vector2d pixel(100.25, 400.75);
  Ray ray = worldRayFromPixel(c, pixel);
  EXPECT_NEAR(ray.direction.norm(), 1.0, 1e-12);
  Eigen::Vector3d point = ray.origin + 2.0 * ray.direction;
  EXPECT_LT((*projectToPixel(c, point) - pixel).norm(), 1e-6);
}

TEST(Camera, LookAtRotation) {
  Eigen::Vector3d eye(1, 2, 0.5), target(0, 0, 0.1);
  Eigen::Matrix3d R = lookAtRotation(eye, target, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(isRotation(R, 1e-12));
  EXPECT_LT((R.row(2).transpose() - (target - eye).normalized()).norm(), 1e-12);
  EXPECT_LT(R.row(1).dot(Eigen::Vector3d::UnitZ()), 0.0);  // image down is world down
  // Straight down the z axis still gives a rotation.
  EXPECT_TRUE(isRotation(lookAtRotation({0, 0, 2}, {0, 0, 0}, Eigen::Vector3d::UnitZ()), 1e-12));
}

TEST(Camera, IsRotationRejectsScaleAndReflection) {
  EXPECT_TRUE(isRotation(Eigen::Matrix3d::Identity()));
  EXPECT_FALSE(isRotation(Eigen::Matrix3d::Identity() * 1.01));
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(isRotation(reflection));
}
