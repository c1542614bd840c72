#include "dome/btf/rig_layout.h"

#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace dome;
using namespace dome::btf;

namespace {

Rig domeRig(const std::vector<Eigen::Vector3d>& directions) {
  DomeRigSpec spec;
  spec.directions = directions;
  spec.radius = 1.0;
  return buildDomeRig(spec);
}

float angleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * float(180 / M_PI);
}

// The largest angle from a point of the dome (theta <= lowest) to its nearest
// layout direction, over a dense grid: the radius of the biggest hole.
float largestHoleDeg(const DirectionLayout& layout, float lowestDeg) {
  float worst = 0;
  for (float theta = 0; theta <= lowestDeg; theta += 0.5f)
    for (float phi = 0; phi < 360; phi += 0.5f) {
      const float t = theta * float(M_PI / 180), p = phi * float(M_PI / 180);
      Eigen::Vector3f d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
      float nearest = 180;
      for (const Eigen::Vector3f& x : layout.directions) nearest = std::min(nearest, angleDeg(d, x));
      worst = std::max(worst, nearest);
    }
  return worst;
}

}  // namespace

TEST(RigLayout, TheBonnDomeGivesTheBonnLayout) {
  RigLayout layout = rigLayout(domeRig(bonnDomeDirections(10)), Eigen::Vector3d::Zero());
  EXPECT_TRUE(sameDirections(layout.views, bonnLayout(10), 1e-5f));
  EXPECT_TRUE(sameDirections(layout.lights, bonnLayout(10), 1e-5f));
  EXPECT_EQ(layout.rigViews, 151u);
  // The spec's rings: nearest neighbours 5.9 to 11 degrees apart, median 9.37.
  EXPECT_NEAR(layout.spacingDeg, 9.37f, 0.02f);
  EXPECT_NEAR(layout.maxGapDeg, 1.25f * 11.f, 0.01f);
}

TEST(RigLayout, ACapRigIsFilledDownToSeventyFiveDegrees) {
  // The first 4 Bonn rings: 31 cameras within 30 degrees of the zenith.
  const std::vector<Eigen::Vector3d> cap = bonnDomeDirections(4);
  RigLayout layout = rigLayout(domeRig(cap), Eigen::Vector3d::Zero());
  ASSERT_GT(layout.views.size(), cap.size());
  EXPECT_LE(layout.views.size(), RigLayoutOptions{}.maxDirections);
  for (size_t i = 0; i < cap.size(); ++i)  // the rig's own first, in its order
    EXPECT_LT(angleDeg(layout.views.directions[i], cap[i].cast<float>()), 1e-4f);
  // Every direction of the dome is near a layout direction: within the gap.
  EXPECT_LT(largestHoleDeg(layout.views, 75), layout.maxGapDeg);
  // Without the fill there is a hole of about 45 degrees.
  DirectionLayout rigOnly{"rig", std::vector<Eigen::Vector3f>(layout.views.directions.begin(),
                                                              layout.views.directions.begin() + 31)};
  EXPECT_GT(largestHoleDeg(rigOnly, 75), 40.f);
}

TEST(RigLayout, ASparseDomeIsItsOwnLayout) {
  for (size_t every : {3, 5}) {
  SCOPED_TRACE(every);
  std::vector<Eigen::Vector3d> all = bonnDomeDirections(10), sparse;
  for (size_t i = 0; i < all.size(); i += every) sparse.push_back(all[i]);
  RigLayout layout = rigLayout(domeRig(sparse), Eigen::Vector3d::Zero());
  EXPECT_EQ(layout.views.size(), sparse.size());
  EXPECT_EQ(layout.lights.size(), sparse.size());
  std::vector<float> nn = nearestNeighbourAngles(layout.views.directions);
  EXPECT_NEAR(layout.maxGapDeg, 1.25f * *std::max_element(nn.begin(), nn.end()), 1e-4f);
  EXPECT_LT(largestHoleDeg(layout.views, 75), 2 * layout.maxGapDeg);
  }
}

TEST(RigLayout, AFillThatWouldExceedTheBudgetIsCoarser) {
  RigLayoutOptions options;
  options.maxDirections = 60;
  RigLayout layout = rigLayout(domeRig(bonnDomeDirections(4)), Eigen::Vector3d::Zero(), options);
  EXPECT_GT(layout.views.size(), 31u);
  EXPECT_LE(layout.views.size(), 60u);
}

TEST(RigLayout, DirectionsAreSeenFromTheObjectAndBelowTheHorizonLeftOut) {
  Rig rig = domeRig(bonnDomeDirections(10));
  rig.cameras[0].t = -rig.cameras[0].R * Eigen::Vector3d(0.5, 0, -0.2);  // a camera below the object
  Light sun;
  sun.id = 1000;
  sun.type = Light::Type::Directional;
  sun.direction = Eigen::Vector3d(0, 1, 1).normalized();
  rig.lights.push_back(sun);
  const Eigen::Vector3d centre(0, 0, 0.1);
  std::vector<Eigen::Vector3f> cameras = rigCameraDirections(rig, centre), lights = rigLightDirections(rig, centre);
  EXPECT_EQ(cameras.size(), 150u);
  ASSERT_EQ(lights.size(), 152u);
  EXPECT_LT(angleDeg(lights.back(), sun.direction.cast<float>()), 1e-5f);
  // Light 0 (the zenith flash, 1 m up) is straight above the centre too.
  EXPECT_LT(angleDeg(lights[0], Eigen::Vector3f::UnitZ()), 1e-5f);
  // Seen from 10 cm above the dome's centre, the 45-degree ring (cameras 43
  // to 60; camera 0 is left out) is lower in the sky: 49.4 degrees.
  EXPECT_NEAR(std::acos(cameras[49].z()) * 180 / M_PI, 49.4, 0.05);

  Rig below = rig;
  for (Camera& c : below.cameras) c.t = -c.R * Eigen::Vector3d(c.center().x(), c.center().y(), -std::abs(c.center().z()) - 0.1);
  EXPECT_THROW(rigLayout(below, Eigen::Vector3d::Zero()), InputError);
}
