#include "dome/btf/light_sampling.h"

#include "dome/btf/analytic_brdf.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/random.h"
#include "render/chi_square.h"

#include <gtest/gtest.h>

using namespace dome::btf;
using dome::render::test::ChiSquareTest;

TEST(EqualAreaMap, RoundTripsAndStaysOnTheHemisphere) {
  dome::Rng rng(5);
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector2f u(rng.uniformFloat(), rng.uniformFloat());
    Eigen::Vector3f w = hemisphereFromSquare(u);
    EXPECT_NEAR(w.norm(), 1.f, 1e-5f);
    EXPECT_GE(w.z(), 0.f);
    Eigen::Vector2f back = squareFromHemisphere(w);
    ASSERT_NEAR(back.x(), u.x(), 2e-4f) << u.transpose();
    ASSERT_NEAR(back.y(), u.y(), 2e-4f) << u.transpose();
  }
  // The square's centre is the normal, its boundary the horizon.
  EXPECT_NEAR(hemisphereFromSquare({0.5f, 0.5f}).z(), 1.f, 1e-6f);
  EXPECT_NEAR(hemisphereFromSquare({0.f, 0.3f}).z(), 0.f, 1e-6f);
  EXPECT_NEAR(hemisphereFromSquare({0.8f, 1.f}).z(), 0.f, 1e-6f);
}

// Equal area: uniform points of the square are uniform over the hemisphere.
TEST(EqualAreaMap, UniformSquareIsUniformHemisphere) {
  ChiSquareTest t;
  t.sample = [](const Eigen::Vector2f& u, float) -> std::optional<Eigen::Vector3f> { return hemisphereFromSquare(u); };
  t.pdf = [](const Eigen::Vector3f& w) { return w.z() > 0 ? 1.0 / (2 * M_PI) : 0.0; };
  auto r = t.run(11);
  EXPECT_TRUE(r.passed) << r.message;
}

namespace {
// Prototypes over the Bonn layout: Lambert (row 0) and a glossy GGX lobe (row 1).
Eigen::MatrixXf analyticPrototypes(const DirectionLayout& layout) {
  Btf btf = analyticBtf(2, 1, layout, layout, [](size_t t) {
    AnalyticMaterial m;
    m.kd = Eigen::Vector3f::Constant(t == 0 ? 0.8f : 0.05f);
    m.ks = Eigen::Vector3f::Constant(t == 0 ? 0.f : 0.6f);
    m.alphaX = m.alphaY = 0.2f;
    return m;
  });
  return texelMatrix(btf);
}
}  // namespace

TEST(LightSamplingTables, LambertTableFollowsTheCosine) {
  DirectionLayout layout = bonnLayout();
  LightSamplingTables tables(analyticPrototypes(layout), layout, layout, 16, 2);
  ASSERT_EQ(tables.prototypeCount(), 2);
  ASSERT_EQ(tables.viewCount(), 151);
  // Piecewise constant over 16 x 16 equal-area cells: a cell's density is
  // the mean of cos / pi over it, up to the interpolation of the samples
  // (flat triangles: a few % low, mostly normalised away) and the constant
  // extension below the lowest ring. Checked where theta < 70 degrees.
  const int g = 16, fine = 8;
  for (int iy = 0; iy < g; ++iy)
    for (int ix = 0; ix < g; ++ix) {
      double meanCos = 0;
      for (int a = 0; a < fine; ++a)
        for (int b = 0; b < fine; ++b)
          meanCos += hemisphereFromSquare({(ix + (a + 0.5f) / fine) / g, (iy + (b + 0.5f) / fine) / g}).z();
      meanCos /= fine * fine;
      Eigen::Vector3f centre = hemisphereFromSquare({(ix + 0.5f) / g, (iy + 0.5f) / g});
      if (centre.z() < std::cos(70 * M_PI / 180)) continue;
      for (int view : {0, 17, 90, 150})
        EXPECT_NEAR(tables.pdf(0, view, centre), meanCos / M_PI, 0.08 * meanCos / M_PI) << ix << " " << iy;
    }
  EXPECT_EQ(tables.pdf(0, 0, Eigen::Vector3f(1, 0, -0.1f).normalized()), 0.f);
}

TEST(LightSamplingTables, GlossySampleMatchesItsPdf) {
  DirectionLayout layout = bonnLayout();
  LightSamplingTables tables(analyticPrototypes(layout), layout, layout, 16, 2);
  const int view = 40;  // a view off the normal: the lobe sits around its mirror direction
  ChiSquareTest t;
  t.sample = [&](const Eigen::Vector2f& u, float) -> std::optional<Eigen::Vector3f> {
    float pdf;
    Eigen::Vector3f w = tables.sample(1, view, u, &pdf);
    // The density reported by sample() is pdf()'s.
    if (std::abs(pdf - tables.pdf(1, view, w)) > 1e-3f * pdf) return Eigen::Vector3f(0, 0, -1);
    return w;
  };
  t.pdf = [&](const Eigen::Vector3f& w) { return double(tables.pdf(1, view, w)); };
  auto r = t.run(12);
  EXPECT_TRUE(r.passed) << r.message;
  // Its peak lies near the mirror direction of the view.
  Eigen::Vector3f v = layout.directions[view], mirror(-v.x(), -v.y(), v.z());
  EXPECT_GT(tables.pdf(1, view, mirror), 5 * tables.pdf(1, view, Eigen::Vector3f(v.x(), v.y(), v.z())));
}
