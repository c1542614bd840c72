#include "chi_square.h"
#include "dome/datasets/random.h"
#include "dome/render/integrator.h"
#include "dome/render/sampling.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dome::render {
namespace {

TEST(ChiSquare, GammaQMatchesKnownValues) {
  EXPECT_NEAR(test::regularizedGammaQ(1.0, 2.0), std::exp(-2.0), 1e-12);
  // Chi-square tables: P(chi2_10 > 23.209) = 0.01, P(chi2_1 > 3.841) = 0.05, P(chi2_100 > 135.807) = 0.01.
  EXPECT_NEAR(test::regularizedGammaQ(5.0, 23.209 / 2), 0.01, 1e-4);
  EXPECT_NEAR(test::regularizedGammaQ(0.5, 3.841 / 2), 0.05, 1e-4);
  EXPECT_NEAR(test::regularizedGammaQ(50.0, 135.807 / 2), 0.01, 1e-4);
}

TEST(ChiSquare, RejectsAWrongDensity) {
  // Cosine-distributed samples tested against a uniform hemisphere density must fail.
  test::ChiSquareTest t;
  t.sample = [](const Vec2& u, float) { return std::optional<Vec3>(sampleCosineHemisphere(u)); };
  t.pdf = [](const Vec3& w) { return w.z() > 0 ? 1 / (2 * M_PI) : 0.0; };
  EXPECT_FALSE(t.run(3).passed);
}

TEST(Sampling, CosineHemisphereChiSquare) {
  test::ChiSquareTest t;
  t.sample = [](const Vec2& u, float) { return std::optional<Vec3>(sampleCosineHemisphere(u)); };
  t.pdf = [](const Vec3& w) { return double(cosineHemispherePdf(w.z())); };
  auto r = t.run(1);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Sampling, UniformSphereChiSquare) {
  test::ChiSquareTest t;
  t.sample = [](const Vec2& u, float) { return std::optional<Vec3>(sampleUniformSphere(u)); };
  t.pdf = [](const Vec3&) { return double(uniformSpherePdf()); };
  auto r = t.run(2);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Sampling, ConcentricDiskStaysInside) {
  Rng rng(5);
  for (int i = 0; i < 10000; ++i) EXPECT_LE(sampleUniformDiskConcentric(Vec2(rng.uniformFloat(), rng.uniformFloat())).norm(), 1.0001f);
}

TEST(Distribution1D, SamplesFollowValues) {
  Distribution1D d({1, 0, 3, 4});
  EXPECT_FLOAT_EQ(d.integral(), 2.f);
  std::vector<double> counts(4, 0);
  Rng rng(9);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    float pdf;
    int cell;
    float x = d.sampleContinuous(rng.uniformFloat(), &pdf, &cell);
    ASSERT_EQ(cell, std::min(3, int(x * 4)));
    ASSERT_FLOAT_EQ(pdf, d.pdf(x));
    counts[size_t(cell)] += 1;
  }
  EXPECT_EQ(counts[1], 0);
  auto r = test::chiSquareFromCounts(counts, {n / 8.0, 0, 3 * n / 8.0, 4 * n / 8.0}, n, 0.01, test::kChiSquareTestCount);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Distribution2D, DensityIntegratesToOneAndMatchesSamples) {
  std::vector<float> v{1, 2, 0, 4, 5, 6};  // 3 x 2
  Distribution2D d(v, 3, 2);
  double integral = 0;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) integral += d.pdf(Vec2((x + 0.5f) / 3, (y + 0.5f) / 2)) / 6;
  EXPECT_NEAR(integral, 1.0, 1e-6);
  std::vector<double> counts(6, 0), expected(6);
  Rng rng(4);
  const int n = 120000;
  for (int i = 0; i < n; ++i) {
    float pdf;
    Vec2 p = d.sampleContinuous(Vec2(rng.uniformFloat(), rng.uniformFloat()), &pdf);
    ASSERT_FLOAT_EQ(pdf, d.pdf(p));
    counts[size_t(std::min(1, int(p.y() * 2)) * 3 + std::min(2, int(p.x() * 3)))] += 1;
  }
  for (int i = 0; i < 6; ++i) expected[size_t(i)] = n * v[size_t(i)] / 18.0;
  auto r = test::chiSquareFromCounts(counts, expected, n, 0.01, test::kChiSquareTestCount);
  EXPECT_TRUE(r.passed) << r.message;
}

// Filter sampling: the histogram of offsets follows the filter's profile.
class FilterSamplerTest : public ::testing::TestWithParam<PixelFilter> {};
TEST_P(FilterSamplerTest, OffsetsFollowTheProfile) {
  PixelFilter f = GetParam();
  FilterSampler sampler(f, 0);
  float r = sampler.radius();
  const int bins = 40, n = 200000;
  std::vector<double> counts(bins, 0), expected(bins, 0);
  Rng rng(11);
  for (int i = 0; i < n; ++i) {
    Vec2 o = sampler.sample(Vec2(rng.uniformFloat(), rng.uniformFloat()));
    ASSERT_LE(std::abs(o.x()), r * 1.0001f);
    counts[size_t(std::clamp(int((o.x() + r) / (2 * r) * bins), 0, bins - 1))] += 1;
  }
  double total = 0;
  for (int b = 0; b < bins; ++b) {
    for (int k = 0; k < 50; ++k)
      expected[size_t(b)] += FilterSampler::evaluate(f, r, -r + 2 * r * (b + (k + 0.5f) / 50) / bins);
    total += expected[size_t(b)];
  }
  for (auto& e : expected) e *= n / total;
  auto res = test::chiSquareFromCounts(counts, expected, n, 0.01, test::kChiSquareTestCount);
  EXPECT_TRUE(res.passed) << res.message;
}
INSTANTIATE_TEST_SUITE_P(Filters, FilterSamplerTest,
                         ::testing::Values(PixelFilter::Box, PixelFilter::Gaussian, PixelFilter::BlackmanHarris));

}  // namespace
}  // namespace dome::render

namespace dome::render {
namespace {

TEST(SobolSampler, EveryPowerOfTwoPrefixIsStratifiedInEachPair) {
  // The first 2^m points of each 2D pair of one pixel form a (0, m, 2)-net:
  // one point in every elementary interval of area 2^-m (Owen scrambling and
  // the index shuffle keep that).
  const int m = 8, n = 1 << m;
  for (int pair = 0; pair < 3; ++pair) {
    std::vector<Vec2> points;
    for (int i = 0; i < n; ++i) {
      SobolSampler s(42, 1234, uint32_t(i));
      Vec2 p;
      for (int d = 0; d <= pair; ++d) p = s.get2D();
      points.push_back(p);
    }
    for (int k = 0; k <= m; ++k) {
      int nx = 1 << k, ny = n / nx;
      std::vector<int> cells(size_t(n), 0);
      for (const Vec2& p : points) ++cells[size_t(int(p.y() * ny) * nx + int(p.x() * nx))];
      for (int c : cells) ASSERT_EQ(c, 1) << "pair " << pair << " grid " << nx << "x" << ny;
    }
  }
  // 1D dimensions are stratified too.
  std::vector<int> strata(size_t(n), 0);
  for (int i = 0; i < n; ++i) ++strata[size_t(SobolSampler(42, 9, uint32_t(i)).get1D() * n)];
  for (int c : strata) EXPECT_EQ(c, 1);
}

TEST(SobolSampler, PixelsAndDimensionsAreDecorrelated) {
  // Means over many pixels are uniform, and the same sample index in two
  // pixels (or two pairs of one pixel) gives different points.
  double mean = 0, cross = 0;
  const int n = 20000;
  for (int p = 0; p < n; ++p) {
    SobolSampler s(1, uint64_t(p), 3);
    Vec2 a = s.get2D(), b = s.get2D();
    mean += a.x() + a.y() + b.x() + b.y();
    cross += (a.x() - 0.5) * (b.x() - 0.5);
  }
  EXPECT_NEAR(mean / (4 * n), 0.5, 0.01);
  EXPECT_NEAR(cross / n, 0.0, 0.005);
  EXPECT_NE(SobolSampler(1, 5, 0).get2D().x(), SobolSampler(1, 6, 0).get2D().x());
  EXPECT_EQ(sobolDimension1(1), 1u << 31);
  EXPECT_EQ(sobolDimension1(2), 3u << 30);
  EXPECT_EQ(reverseBits32(1), 1u << 31);
}

}  // namespace
}  // namespace dome::render
