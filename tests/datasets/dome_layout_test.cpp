#include "dome/datasets/dome_layout.h"

#include <gtest/gtest.h>
#include <cmath>

using namespace dome;

TEST(DomeLayout, BonnLayoutMatchesTheSpecTable) {
  const double theta[] = {0, 11, 23.5, 30, 37.5, 45, 52.5, 60, 67.5, 75};
  const int count[] = {1, 6, 12, 12, 12, 18, 18, 24, 24, 24};
  const double offset[] = {0, 15, 0, 15, 0, 0, 7.5, 0, 7.5, 0};
  auto directions = bonnDomeDirections();
  ASSERT_EQ(directions.size(), 151u);
  size_t id = 0;
  for (int ring = 0; ring < 10; ++ring) {
    for (int k = 0; k < count[ring]; ++k, ++id) {
      const Eigen::Vector3d& d = directions[id];
      EXPECT_NEAR(d.norm(), 1.0, 1e-12);
      EXPECT_NEAR(std::acos(d.z()) * 180 / M_PI, theta[ring], 1e-9) << "id " << id;
      if (ring == 0) continue;
      double phi = std::atan2(d.y(), d.x()) * 180 / M_PI;
      double expected = offset[ring] + 360.0 * k / count[ring];
      double difference = std::remainder(phi - expected, 360.0);
      EXPECT_NEAR(difference, 0.0, 1e-9) << "id " << id;
    }
  }
}

TEST(DomeLayout, FirstRings) {
  EXPECT_EQ(bonnDomeDirections(1).size(), 1u);
  EXPECT_EQ(bonnDomeDirections(7).size(), 79u);  // the first seven rings
  EXPECT_THROW(bonnDomeDirections(11), std::invalid_argument);
  auto all = bonnDomeDirections();
  auto some = bonnDomeDirections(4);
  for (size_t i = 0; i < some.size(); ++i) EXPECT_EQ(some[i], all[i]);
}

TEST(DomeLayout, RigBuilderLooksAtTargetWithCoLocatedFlash) {
  DomeRigSpec spec;
  spec.radius = 0.65;
  spec.target = Eigen::Vector3d(0.01, -0.02, 0.03);
  spec.width = 320;
  spec.height = 240;
  spec.focalPx = 500;
  Rig rig = buildDomeRig(spec);
  ASSERT_EQ(rig.cameras.size(), 151u);
  ASSERT_EQ(rig.lights.size(), 151u);
  for (size_t i = 0; i < 151; ++i) {
    const Camera& c = rig.cameras[i];
    EXPECT_TRUE(isRotation(c.R, 1e-12));
    EXPECT_NEAR((c.center() - spec.target).norm(), 0.65, 1e-12);
    EXPECT_NEAR(((c.center() - spec.target).normalized() - spec.directions[i]).norm(), 0, 1e-12);
    auto p = projectToPixel(c, spec.target);
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->x(), 159.5, 1e-9);
    EXPECT_NEAR(p->y(), 119.5, 1e-9);
    EXPECT_EQ(c.flash, int(i));
    EXPECT_LT((rig.lights[i].position - c.center()).norm(), 1e-12);
    // World up appears up in the image (for cameras off the axis).
    if (i > 0) {
      auto above = projectToPixel(c, spec.target + Eigen::Vector3d(0, 0, 0.01));
      EXPECT_LT(above->y(), p->y());
    }
  }
}

TEST(DomeLayout, FlashOffsetIsAboveTheLens) {
  DomeRigSpec spec;
  spec.directions = bonnDomeDirections(3);
  spec.flashOffset = 0.04;
  Rig rig = buildDomeRig(spec);
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    Eigen::Vector3d offset = rig.lights[i].position - rig.cameras[i].center();
    EXPECT_NEAR(offset.norm(), 0.04, 1e-12);
    Eigen::Vector3d inCamera = rig.cameras[i].R * offset;
    EXPECT_NEAR(inCamera.y(), -0.04, 1e-12);  // -y_cam is the image's up
  }
}
