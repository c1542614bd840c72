#include "dome/datasets/mesostructure.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dome/datasets/error.h"
#include "dome/datasets/noise.h"
#include "dome/datasets/random.h"

using namespace dome;

TEST(Noise, GradientNoiseVanishesOnTheLatticeAndIsBounded) {
  for (int x = -3; x <= 3; ++x) EXPECT_DOUBLE_EQ(gradientNoise(Eigen::Vector3d(x, 2 * x, -x)), 0.0);
  Rng rng(1);
  double lo = 0, hi = 0;
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d p(rng.uniformDouble() * 50, rng.uniformDouble() * 50, rng.uniformDouble() * 50);
    double n = gradientNoise(p);
    lo = std::min(lo, n), hi = std::max(hi, n);
    EXPECT_EQ(n, gradientNoise(p));
  }
  EXPECT_GE(lo, -1.5);
  EXPECT_LE(hi, 1.5);
  EXPECT_LT(lo, -0.3);
  EXPECT_GT(hi, 0.3);
}

TEST(Noise, WorleyDistancesAreOrderedAndBounded) {
  Rng rng(2);
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d p(rng.uniformDouble() * 10, rng.uniformDouble() * 10, rng.uniformDouble() * 10);
    WorleyDistances w = worleyNoise(p, 3);
    EXPECT_LE(w.f1, w.f2);
    EXPECT_LT(w.f1, std::sqrt(3.0));  // a feature point in the own cell is at most a diagonal away
  }
}

TEST(Mesostructure, FlatVariantHasNoHeight) {
  for (const char* name : {"leather", "fabric", "wood"}) {
    MesoMaterial m = makeMesoMaterial(name);
    m.heightScale = 0;
    EXPECT_EQ(m.height({0.001, 0.002, 0.003}), 0.0);
    EXPECT_EQ(m.maxHeight(), 0.0);
  }
}

TEST(Mesostructure, HeightsStayWithinTheirBoundAndVary) {
  Rng rng(4);
  for (const char* name : {"leather", "fabric", "wood"}) {
    MesoMaterial m = makeMesoMaterial(name);
    double lo = 1, hi = -1;
    for (int i = 0; i < 20000; ++i) {
      Eigen::Vector3d p(rng.uniformDouble() * 0.03, rng.uniformDouble() * 0.03, 0.01);
      double h = m.height(p);
      EXPECT_LE(std::abs(h), m.maxHeight() + 1e-12) << name;
      lo = std::min(lo, h), hi = std::max(hi, h);
    }
    EXPECT_GT(hi - lo, 0.4 * m.maxHeight()) << name;
  }
}

TEST(Mesostructure, LeatherGroovesAreDarkerAndRougherThanPlateaus) {
  MesoMaterial m = makeMesoMaterial("leather");
  Rng rng(5);
  double darkLow = 0, darkHigh = 0, roughLow = 0, roughHigh = 0;
  int low = 0, high = 0;
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d p(rng.uniformDouble() * 0.02, rng.uniformDouble() * 0.02, 0);
    double h = m.height(p);
    SvbrdfSample s = m.svbrdf(p);
    if (h < -0.3 * m.leatherGroove) darkLow += s.albedo.sum(), roughLow += s.alphaU, ++low;
    if (h > 0.2 * m.leatherGroove) darkHigh += s.albedo.sum(), roughHigh += s.alphaU, ++high;
  }
  ASSERT_GT(low, 100);
  ASSERT_GT(high, 100);
  EXPECT_LT(darkLow / low, darkHigh / high);
  EXPECT_GT(roughLow / low, roughHigh / high);
}

TEST(Mesostructure, FabricAnisotropyFollowsTheThreads) {
  MesoMaterial m = makeMesoMaterial("fabric");
  m.fibreDirection = Eigen::Vector3d(1, 1, 0).normalized();
  // The u axis of the surface coordinates is the fibre direction.
  Eigen::Vector2d uv0 = m.surfaceUv({0.01, 0.02, 0.0}), uv1 = m.surfaceUv(Eigen::Vector3d(0.01, 0.02, 0.0) + 1e-3 * m.fibreDirection);
  EXPECT_NEAR((uv1 - uv0 - Eigen::Vector2d(1e-3, 0)).norm(), 0.0, 1e-12);
  Rng rng(6);
  int warp = 0, weft = 0;
  for (int i = 0; i < 5000; ++i) {
    Eigen::Vector3d p(rng.uniformDouble() * 0.01, rng.uniformDouble() * 0.01, 0);
    SvbrdfSample s = m.svbrdf(p);
    // Warp on top: smooth along u; weft on top: smooth along v.
    if (s.alphaU < s.alphaV) ++warp;
    else if (s.alphaU > s.alphaV) ++weft;
    else ADD_FAILURE() << "isotropic fabric lobe";
    bool warpColour = (s.albedo.normalized() - m.warpColour.normalized()).norm() < 1e-9;
    EXPECT_EQ(warpColour, s.alphaU < s.alphaV);
  }
  // A plain weave shows both about equally.
  EXPECT_NEAR(double(warp) / (warp + weft), 0.5, 0.1);
}

TEST(Mesostructure, WoodRingsRepeatAtTheRingSpacing) {
  MesoMaterial m = makeMesoMaterial("wood");
  m.logAxis = Eigen::Vector3d::UnitX();
  m.logCentre = Eigen::Vector3d(0, -0.05, 0);
  // Walk radially (along y): the fraction of late wood is that of one ring's late band.
  int late = 0, n = 4000;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p(0.001, 0.05 * i / n, 0.0);
    late += m.svbrdf(p).albedo.x() < 0.5 * (m.earlyColour.x() + m.lateColour.x());
  }
  EXPECT_GT(double(late) / n, 0.1);
  EXPECT_LT(double(late) / n, 0.45);
}

TEST(Mesostructure, JsonRoundTripAndErrors) {
  MesoMaterial m = makeMesoMaterial("fabric");
  m.seed = 99;
  m.fabricPeriod = 2e-3;
  m.warpColour = Eigen::Vector3d(0.1, 0.2, 0.3);
  MesoMaterial back = mesoMaterialFromJson(jsonFromMesoMaterial(m), "test");
  EXPECT_EQ(jsonFromMesoMaterial(back), jsonFromMesoMaterial(m));
  Eigen::Vector3d p(0.0012, 0.0034, 0.0);
  EXPECT_EQ(back.height(p), m.height(p));
  EXPECT_THROW(mesoMaterialFromJson({{"kind", "velvet"}}, "x"), InputError);
  EXPECT_THROW(mesoMaterialFromJson({{"kind", "wood"}, {"ring_spacing", "wide"}}, "x"), InputError);
  EXPECT_THROW(mesoMaterialFromJson({{"kind", "wood"}, {"log_axis", {1, 2}}}, "x"), InputError);
  // A misspelt parameter is refused, not left at its default.
  try {
    mesoMaterialFromJson({{"kind", "wood"}, {"pore_sise", 1e-4}}, "m.json");
    ADD_FAILURE() << "pore_sise accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "m.json: unknown key \"pore_sise\" (did you mean \"pore_size\"?)");
  }
  try {
    mesoMaterialFromJson({{"kind", "wood"}, {"pore_size", "x"}}, "groundtruth/material.json");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pore_size"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("groundtruth/material.json"), std::string::npos);
  }
}
