#include "dome/datasets/ray_caster.h"

#include <gtest/gtest.h>

#include "dome/datasets/shapes.h"

using namespace dome;

TEST(RayCaster, HitsASphereAtTheAnalyticDistance) {
  RayCaster caster(makeIcosphere(1.0, 5));
  for (float offset : {0.f, 0.3f, -0.5f}) {
    RayHit hit = caster.intersect({offset, 0, 5}, {0, 0, -1});
    ASSERT_TRUE(hit.valid());
    // The polygonal sphere is inscribed: the hit lies a little inside the true sphere.
    float expected = 5.f - std::sqrt(1.f - offset * offset);
    EXPECT_NEAR(hit.t, expected, 2e-3f);
    EXPECT_GT(hit.geometricNormal.z(), 0.f);  // outward normal faces the ray's origin
  }
  EXPECT_FALSE(caster.intersect({2, 0, 5}, {0, 0, -1}).valid());
}

TEST(RayCaster, OcclusionRespectsTheSegment) {
  RayCaster caster(makeBox({-1, -1, -1}, {1, 1, 1}));
  EXPECT_TRUE(caster.occluded({0, 0, 5}, {0, 0, -1}));
  EXPECT_FALSE(caster.occluded({0, 0, 5}, {0, 0, -1}, 0.f, 3.9f));
  EXPECT_TRUE(caster.occluded({0, 0, 5}, {0, 0, -1}, 0.f, 4.1f));
  EXPECT_FALSE(caster.occluded({0, 0, 5}, {0, 0, 1}));
}

TEST(RayCaster, SeveralMeshesKeepTheirIds) {
  RayCaster caster;
  caster.addMesh(makeIcosphere(0.5, 2, {0, 0, 0}));
  caster.addMesh(makeIcosphere(0.5, 2, {3, 0, 0}));
  caster.commit();
  EXPECT_EQ(caster.intersect({0, 0, 5}, {0, 0, -1}).meshId, 0u);
  EXPECT_EQ(caster.intersect({3, 0, 5}, {0, 0, -1}).meshId, 1u);
}
