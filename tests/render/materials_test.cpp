#include "chi_square.h"
#include "dome/datasets/random.h"
#include "dome/render/materials.h"
#include "dome/render/sampling.h"
#include "dome/render/svbrdf.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dome::render {
namespace {

Vec3 direction(float thetaDeg, float phiDeg) {
  float t = thetaDeg * kPi / 180, p = phiDeg * kPi / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

// Integral of g over the upper hemisphere, midpoint rule in (cos theta, phi).
template <class G>
double hemisphereIntegral(G g, int n = 400) {
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      float z = (i + 0.5f) / n, phi = 2 * kPi * (j + 0.5f) / (2 * n);
      float r = std::sqrt(1 - z * z);
      sum += g(Vec3(r * std::cos(phi), r * std::sin(phi), z));
    }
  return sum * (2 * M_PI) / (2.0 * n * n);
}

TEST(Ggx, DistributionIsNormalised) {
  for (auto d : {GgxDistribution(0.3f, 0.3f), GgxDistribution(0.15f, 0.6f)}) {
    EXPECT_NEAR(hemisphereIntegral([&](const Vec3& m) { return d.D(m) * m.z(); }, 800), 1.0, 5e-3);
    Vec3 wo = direction(60, 30);
    EXPECT_NEAR(hemisphereIntegral([&](const Vec3& m) { return d.visibleD(wo, m); }, 800), 1.0, 5e-3);
  }
}

class VndfChiSquare : public ::testing::TestWithParam<std::tuple<float, float, float>> {};
TEST_P(VndfChiSquare, SamplesMatchVisibleDensity) {
  auto [ax, ay, theta] = GetParam();
  GgxDistribution d(ax, ay);
  Vec3 wo = direction(theta, 40);
  test::ChiSquareTest t;
  t.sample = [&](const Vec2& u, float) { return std::optional<Vec3>(d.sampleVisibleNormal(wo, u)); };
  t.pdf = [&](const Vec3& m) { return double(d.visibleD(wo, m)); };
  auto r = t.run(17);
  EXPECT_TRUE(r.passed) << r.message;
}
INSTANTIATE_TEST_SUITE_P(Alphas, VndfChiSquare,
                         ::testing::Values(std::make_tuple(0.4f, 0.4f, 30.f), std::make_tuple(0.2f, 0.6f, 70.f)));

// Chi-square of a material's sample() against its pdf() for one wo.
test::ChiSquareResult materialChiSquare(const Material& m, const Vec3& wo, uint64_t seed) {
  ShadingPoint sp;
  test::ChiSquareTest t;
  t.sample = [&](const Vec2& u, float uc) -> std::optional<Vec3> {
    auto s = m.sample(sp, wo, u, uc);
    if (!s) return std::nullopt;
    return s->wi;
  };
  t.pdf = [&](const Vec3& wi) { return double(m.pdf(sp, wo, wi)); };
  return t.run(seed);
}

TEST(Lambert, SamplingChiSquare) {
  LambertMaterial m(RGB(0.5f, 0.6f, 0.7f));
  auto r = materialChiSquare(m, direction(40, 10), 5);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Conductor, SamplingChiSquare) {
  ConductorMaterial m(GgxDistribution(0.3f, 0.5f), ConductorFresnel::fromF0(RGB(0.9f, 0.6f, 0.3f)));
  auto r = materialChiSquare(m, direction(55, 20), 6);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(RoughPlastic, SamplingChiSquare) {
  PlasticLobes l;
  l.diffuse = RGB(0.4f, 0.5f, 0.2f);
  l.distribution = GgxDistribution(0.3f, 0.3f);
  RoughPlasticMaterial m(l);
  auto r = materialChiSquare(m, direction(65, 30), 7);
  EXPECT_TRUE(r.passed) << r.message;
}

// Sample weights, evaluate() and pdf() must agree: value = evaluate / pdf, and
// the mean weight (directional albedo) equals the quadrature of evaluate().
void checkConsistency(const Material& m, const Vec3& wo) {
  ShadingPoint sp;
  Rng rng(21);
  RGB mean = RGB::Zero();
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    auto s = m.sample(sp, wo, Vec2(rng.uniformFloat(), rng.uniformFloat()), rng.uniformFloat());
    if (!s) continue;
    mean += s->value / n;
    if (i < 1000 && !(s->flags & kBsdfSpecular)) {
      RGB expected = m.evaluate(sp, wo, s->wi) / m.pdf(sp, wo, s->wi);
      ASSERT_NEAR(s->value[1], expected[1], 1e-3f * std::max(1.f, expected[1]));
      ASSERT_NEAR(s->pdf, m.pdf(sp, wo, s->wi), 1e-3f * s->pdf);
    }
  }
  double quad = hemisphereIntegral([&](const Vec3& wi) { return double(m.evaluate(sp, wo, wi)[1]); }, 600);
  EXPECT_NEAR(mean[1], quad, 0.01 * quad + 2e-3);
  EXPECT_LE(mean.maxCoeff(), 1.0 + 0.01);  // no energy gain
}

TEST(Materials, SampleWeightsAgreeWithEvaluateAndConserveEnergy) {
  LambertMaterial lambert(RGB(0.3f, 0.9f, 0.5f));
  ConductorMaterial conductor(GgxDistribution(0.25f, 0.5f), ConductorFresnel::fromIor(RGB(0.2f, 0.9f, 1.1f), RGB(3.9f, 2.4f, 2.1f)));
  PlasticLobes l;
  l.diffuse = RGB::Constant(0.9f);
  l.distribution = GgxDistribution(0.2f, 0.2f);
  RoughPlasticMaterial plastic(l);
  for (float theta : {10.f, 45.f, 75.f}) {
    SCOPED_TRACE(theta);
    checkConsistency(lambert, direction(theta, 0));
    checkConsistency(conductor, direction(theta, 60));
    checkConsistency(plastic, direction(theta, 120));
  }
  // A white Lambert reflects everything.
  LambertMaterial white(RGB::Ones());
  ShadingPoint sp;
  EXPECT_NEAR(hemisphereIntegral([&](const Vec3& wi) { return double(white.evaluate(sp, direction(30, 0), wi)[0]); }), 1.0, 1e-3);
}

TEST(Materials, AreReciprocal) {
  ConductorMaterial conductor(GgxDistribution(0.3f, 0.6f), ConductorFresnel::fromF0(RGB(0.9f, 0.8f, 0.5f)));
  PlasticLobes l;
  RoughPlasticMaterial plastic(l);
  ShadingPoint sp;
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    Vec3 a = sampleCosineHemisphere(Vec2(rng.uniformFloat(), rng.uniformFloat()));
    Vec3 b = sampleCosineHemisphere(Vec2(rng.uniformFloat(), rng.uniformFloat()));
    for (const Material* m : {static_cast<const Material*>(&conductor), static_cast<const Material*>(&plastic)}) {
      float fab = m->evaluate(sp, a, b)[1] / b.z(), fba = m->evaluate(sp, b, a)[1] / a.z();
      EXPECT_NEAR(fab, fba, 1e-4f * std::max(1.f, fab));
    }
  }
}

TEST(Fresnel, ConductorMatchesClosedFormsAndDielectric) {
  // Normal incidence: ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2).
  EXPECT_NEAR(fresnelConductor(1, 0.2f, 3.9f), (0.64f + 15.21f) / (1.44f + 15.21f), 1e-5f);
  for (float c : {1.f, 0.7f, 0.3f, 0.05f}) EXPECT_NEAR(fresnelConductor(c, 1.5f, 0), fresnelDielectric(c, 1.5f), 1e-5f);
  EXPECT_NEAR(fresnelDielectric(1, 1.5f), 0.04f, 1e-6f);
  EXPECT_NEAR(fresnelDielectric(0, 1.5f), 1.f, 1e-6f);
}

TEST(Conductor, SmoothIsAMirror) {
  ConductorMaterial m(GgxDistribution(0, 0), ConductorFresnel::fromF0(RGB::Constant(0.5f)));
  ShadingPoint sp;
  Vec3 wo = direction(30, 45);
  auto s = m.sample(sp, wo, Vec2(0.3f, 0.8f), 0.5f);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->flags & kBsdfSpecular);
  EXPECT_NEAR((s->wi - direction(30, 225)).norm(), 0, 1e-5);
  EXPECT_NEAR(s->value[0], 0.5f + 0.5f * std::pow(1 - wo.z(), 5.f), 1e-5f);
  EXPECT_EQ(m.evaluate(sp, wo, s->wi)[0], 0.f);
}

TEST(Svbrdf, TexturesAreLookedUpAtUv) {
  Image albedo(2, 2);  // top row red, green; bottom row blue, white
  float px[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  for (int i = 0; i < 4; ++i) std::copy(px[i], px[i] + 3, albedo.at(i % 2, i / 2));
  Texture t(albedo);
  EXPECT_TRUE((t.lookup(Vec2(0.25f, 0.75f)) - RGB(1, 0, 0)).abs().maxCoeff() < 1e-6f);  // top left
  EXPECT_TRUE((t.lookup(Vec2(0.25f, 0.25f)) - RGB(0, 0, 1)).abs().maxCoeff() < 1e-6f);  // bottom left
  EXPECT_TRUE((t.lookup(Vec2(0.5f, 0.75f)) - RGB(0.5f, 0.5f, 0)).abs().maxCoeff() < 1e-6f);  // between
  SvbrdfMaps maps;
  maps.albedo = t;
  SvbrdfMaterial m(maps);
  ShadingPoint sp;
  sp.uv = Vec2(0.75f, 0.25f);
  EXPECT_TRUE((m.albedo(sp) - RGB::Ones()).abs().maxCoeff() < 1e-6f);
}

TEST(Svbrdf, FlatMapsEqualPlasticAndNormalMapTiltsTheLobe) {
  SvbrdfMaps maps;
  maps.albedo = Texture(RGB(0.3f, 0.4f, 0.5f));
  maps.roughness = Texture(RGB::Constant(0.4f));
  maps.normal = Texture(RGB(0.5f, 0.5f, 1.f));
  SvbrdfMaterial flat(maps);
  PlasticLobes l;
  l.diffuse = RGB(0.3f, 0.4f, 0.5f);
  l.distribution = GgxDistribution(0.16f, 0.16f);
  RoughPlasticMaterial plastic(l);
  ShadingPoint sp;
  Vec3 wo = direction(40, 0), wi = direction(35, 180);
  EXPECT_NEAR(flat.evaluate(sp, wo, wi)[1], plastic.evaluate(sp, wo, wi)[1], 1e-5f);
  // Tilt the normal toward +x by 20 degrees: the mirror direction of wo = z moves to 40 degrees.
  float t = 20 * kPi / 180;
  maps.normal = Texture(RGB(0.5f + 0.5f * std::sin(t), 0.5f, 0.5f + 0.5f * std::cos(t)));
  SvbrdfMaterial tilted(maps);
  float best = 0, bestTheta = 0;
  for (float th = -80; th <= 80; th += 1) {
    Vec3 w = th >= 0 ? direction(th, 0) : direction(-th, 180);
    float v = tilted.evaluate(sp, Vec3::UnitZ(), w)[1] / w.dot(Vec3(std::sin(t), 0, std::cos(t)));
    if (v > best) best = v, bestTheta = th;
  }
  EXPECT_NEAR(bestTheta, 40, 1.5);
  auto r = materialChiSquare(tilted, direction(30, 90), 8);
  EXPECT_TRUE(r.passed) << r.message;
}

}  // namespace
}  // namespace dome::render
