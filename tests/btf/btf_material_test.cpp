#include "dome/btf/btf_material.h"

#include "dome/btf/btf_file.h"
#include "dome/btf/codec.h"
#include "dome/btf/completion.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "dome/render/integrator.h"
#include "dome/render/sampling.h"
#include "dome/render/scene_file.h"
#include "support/temp_dir.h"
#include "render/chi_square.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include <cmath>

using namespace dome::btf;
using dome::render::BsdfSample;
using dome::render::RGB;
using dome::render::ShadingPoint;
using dome::render::Vec2;
using dome::render::Vec3;
using dome::render::test::ChiSquareTest;

namespace {

// A glossy BTF: two patches of Lambert + GGX (alpha 0.15 and 0.3) over the
// Bonn layout, compressed by LPCA with one cluster per patch.
struct Glossy {
  std::shared_ptr<const Btf> raw;
  std::shared_ptr<const CompressedBtf> lpca;
};
const Glossy& glossy() {
  static const Glossy g = [] {
    DirectionLayout layout = bonnLayout();
    Btf btf = analyticBtf(4, 2, layout, layout, [](size_t t) {
      AnalyticMaterial m;
      bool left = t % 4 < 2;
      m.kd = left ? Eigen::Vector3f(0.1f, 0.05f, 0.02f) : Eigen::Vector3f(0.05f, 0.1f, 0.1f);
      m.ks = Eigen::Vector3f::Constant(left ? 0.8f : 0.5f) * (1 + 0.05f * float(t % 3));
      m.alphaX = m.alphaY = left ? 0.15f : 0.3f;
      return m;
    });
    Glossy g;
    g.lpca = std::make_shared<const CompressedBtf>(
        makeCodec("lpca", {{"clusters", 2}, {"components", 2}, {"max_iterations", 5}})->encode(btf));
    g.raw = std::make_shared<const Btf>(std::move(btf));
    return g;
  }();
  return g;
}

Vec3 fromAngles(double thetaDeg, double phiDeg) {
  double t = thetaDeg * M_PI / 180, p = phiDeg * M_PI / 180;
  return Vec3(float(std::sin(t) * std::cos(p)), float(std::sin(t) * std::sin(p)), float(std::cos(t)));
}

ShadingPoint at(float u, float v) {
  ShadingPoint sp;
  sp.uv = Vec2(u, v);
  return sp;
}

::testing::AssertionResult chiSquare(const BtfMaterial& m, const ShadingPoint& sp, const Vec3& wo, uint64_t seed) {
  ChiSquareTest t;
  t.sample = [&](const Vec2& u, float uc) -> std::optional<Vec3> {
    auto s = m.sample(sp, wo, u, uc);
    if (!s) return std::nullopt;
    return s->wi;
  };
  t.pdf = [&](const Vec3& w) { return double(m.pdf(sp, wo, w)); };
  auto r = t.run(seed);
  if (r.passed) return ::testing::AssertionSuccess() << r.message;
  return ::testing::AssertionFailure() << r.message;
}

// Directional albedo: integral of f cos over the lights, by dense midpoint
// quadrature over an equal-area grid (every cell 2 pi / n^2).
double albedoQuadrature(const BtfMaterial& m, const ShadingPoint& sp, const Vec3& wo, int n = 256) {
  double sum = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      Vec3 wi = hemisphereFromSquare({(x + 0.5f) / n, (y + 0.5f) / n});
      sum += m.evaluate(sp, wo, wi).mean();
    }
  return sum * 2 * M_PI / (double(n) * n);
}

}  // namespace

TEST(BtfMaterial, CosineSamplingMatchesItsPdf) {
  BtfMaterialOptions o;
  o.sampling = BtfSampling::Cosine;
  BtfMaterial m(glossy().raw, o);
  EXPECT_EQ(m.samplingTables(), nullptr);
  EXPECT_TRUE(chiSquare(m, at(0.3f, 0.4f), fromAngles(40, 30), 1));
  EXPECT_NEAR(m.pdf(at(0.3f, 0.4f), fromAngles(40, 30), fromAngles(60, 0)), std::cos(M_PI / 3) / M_PI, 1e-6);
}

TEST(BtfMaterial, DataSamplingOfLpcaMatchesItsPdf) {
  BtfMaterial m(glossy().lpca);
  ASSERT_NE(m.samplingTables(), nullptr);
  EXPECT_EQ(m.samplingTables()->prototypeCount(), 2);
  // Each patch (cluster), views at the normal, between samples and grazing.
  EXPECT_TRUE(chiSquare(m, at(0.1f, 0.3f), fromAngles(0, 0), 2));
  EXPECT_TRUE(chiSquare(m, at(0.2f, 0.7f), fromAngles(37, 100), 3));
  EXPECT_TRUE(chiSquare(m, at(0.8f, 0.6f), fromAngles(72, 250), 4));
}

TEST(BtfMaterial, DataSamplingOfRawMatchesItsPdf) {
  BtfMaterialOptions o;
  o.cosineFraction = 0.05f;
  BtfMaterial m(glossy().raw, o);
  EXPECT_EQ(m.samplingTables()->prototypeCount(), 1);
  EXPECT_TRUE(chiSquare(m, at(0.6f, 0.2f), fromAngles(55, 200), 5));
}

// The sample's weight is evaluate / pdf with the pdf that pdf() reports.
TEST(BtfMaterial, SampleWeightIsValueOverPdf) {
  BtfMaterial m(glossy().lpca);
  dome::Rng rng(7);
  ShadingPoint sp = at(0.3f, 0.6f);
  Vec3 wo = fromAngles(50, 80);
  int got = 0;
  for (int i = 0; i < 2000; ++i) {
    auto s = m.sample(sp, wo, Vec2(rng.uniformFloat(), rng.uniformFloat()), rng.uniformFloat());
    if (!s) continue;
    ++got;
    ASSERT_GT(s->wi.z(), 0.f);
    ASSERT_NEAR(s->wi.norm(), 1.f, 1e-5f);
    float p = m.pdf(sp, wo, s->wi);
    ASSERT_NEAR(s->pdf, p, 1e-6f * p);
    dome::render::RGB want = m.evaluate(sp, wo, s->wi) / p;
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(s->value[c], want[c], 1e-5f * (1 + want[c]));
  }
  EXPECT_GT(got, 1990);
  EXPECT_EQ(m.pdf(sp, wo, Vec3(0.3f, 0, -0.9f).normalized()), 0.f);
  EXPECT_EQ(m.pdf(sp, Vec3(0, 0.2f, -1).normalized(), fromAngles(10, 0)), 0.f);
}

// A vertex's joint query is its three separate calls, bit for bit: raw and
// LPCA (one-pass pair decode), data and cosine sampling, every texel
// filter, directions below the surface included.
TEST(BtfMaterial, EvaluatePdfSampleIsItsThreeCalls) {
  std::vector<std::pair<std::string, std::shared_ptr<const BtfMaterial>>> materials;
  for (BtfSampling sampling : {BtfSampling::Data, BtfSampling::Cosine}) {
    BtfMaterialOptions o;
    o.sampling = sampling;
    const std::string name = sampling == BtfSampling::Data ? "data" : "cosine";
    materials.push_back({"raw, " + name, std::make_shared<const BtfMaterial>(glossy().raw, o)});
    for (auto [filter, filterName] : {std::pair{LpcaEvaluator::TexelFilter::Exact, "exact"},
                                      std::pair{LpcaEvaluator::TexelFilter::Dominant, "dominant"},
                                      std::pair{LpcaEvaluator::TexelFilter::Stochastic, "stochastic"}}) {
      o.texelFilter = filter;
      materials.push_back(
          {"lpca, " + name + ", " + filterName, std::make_shared<const BtfMaterial>(glossy().lpca, o)});
    }
  }
  dome::Rng rng(11);
  int joint = 0;
  for (const auto& [name, m] : materials)
    for (int i = 0; i < 400; ++i) {
      ShadingPoint sp = at(rng.uniformFloat(), rng.uniformFloat());
      sp.filterSample = rng.uniformFloat();
      const Vec3 wo = i % 50 == 0 ? fromAngles(100, 10) : fromAngles(80 * rng.uniformFloat(), 360 * rng.uniformFloat());
      const Vec3 wi = i % 20 == 0 ? fromAngles(95, 40) : fromAngles(89 * rng.uniformFloat(), 360 * rng.uniformFloat());
      const Vec2 u2(rng.uniformFloat(), rng.uniformFloat());
      const float uc = rng.uniformFloat();
      const dome::render::EvaluatedAndSampled got = m->evaluatePdfSample(sp, wo, wi, u2, uc);
      const RGB f = m->evaluate(sp, wo, wi);
      const float pdf = m->pdf(sp, wo, wi);
      const std::optional<BsdfSample> s = m->sample(sp, wo, u2, uc);
      ASSERT_TRUE((got.f == f).all()) << name << ", query " << i;
      ASSERT_EQ(got.pdf, pdf) << name << ", query " << i;
      ASSERT_EQ(got.sample.has_value(), s.has_value()) << name << ", query " << i;
      if (!s) continue;
      ASSERT_EQ(got.sample->wi, s->wi) << name << ", query " << i;
      ASSERT_EQ(got.sample->pdf, s->pdf) << name << ", query " << i;
      ASSERT_TRUE((got.sample->value == s->value).all()) << name << ", query " << i;
      ASSERT_EQ(got.sample->flags, s->flags) << name << ", query " << i;
      joint += wi.z() > 0;
    }
  EXPECT_GT(joint, 3000);  // most queries decoded two directions
}

// The integrator asks for a vertex's light and material sample in one call;
// through the default (three calls) the render is the same, bit for bit.
TEST(BtfMaterial, RenderWithJointQueriesEqualsSeparateCalls) {
  // The material's calls one by one: Material's default evaluatePdfSample.
  class SeparateCalls final : public dome::render::Material {
   public:
    explicit SeparateCalls(std::shared_ptr<const dome::render::Material> m) : m_(std::move(m)) {}
    RGB evaluate(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const override {
      return m_->evaluate(sp, wo, wi);
    }
    std::optional<BsdfSample> sample(const ShadingPoint& sp, const Vec3& wo, const Vec2& u2, float uc) const override {
      return m_->sample(sp, wo, u2, uc);
    }
    float pdf(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const override { return m_->pdf(sp, wo, wi); }
    RGB albedo(const ShadingPoint& sp) const override { return m_->albedo(sp); }
    uint8_t flags() const override { return m_->flags(); }

   private:
    std::shared_ptr<const dome::render::Material> m_;
  };
  dome::TriangleMesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.normals.assign(4, Eigen::Vector3f::UnitZ());
  quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  auto btf = std::make_shared<const BtfMaterial>(glossy().lpca);
  auto renderWith = [&](std::shared_ptr<const dome::render::Material> m) {
    dome::render::Scene scene;
    scene.addMesh(quad, std::move(m));
    scene.setEnvironment(std::make_shared<dome::render::ConstantEnvironment>(RGB(1.0f, 0.8f, 0.6f)));
    scene.commit();
    dome::render::RenderSettings s;
    s.samplesPerPixel = 4, s.maxDepth = 3, s.threads = 2;
    return dome::render::render(scene, dome::render::makeLookAtCamera({0.3, -2.0, 1.6}, {0, 0, 0}, {0, 0, 1}, 50, 24, 18),
                                s);
  };
  const dome::render::Film joint = renderWith(btf), separate = renderWith(std::make_shared<const SeparateCalls>(btf));
  ASSERT_EQ(joint.color.pixels.size(), separate.color.pixels.size());
  EXPECT_EQ(joint.color.pixels, separate.color.pixels);
  double sum = 0;
  for (float v : joint.color.pixels) sum += v;
  EXPECT_GT(sum, 0.0);
}

// Both samplers estimate the directional albedo without bias; on a glossy
// BTF the data-driven one with much less variance per sample.
TEST(BtfMaterial, DataSamplingIsUnbiasedWithLessVariance) {
  BtfMaterialOptions cosineOptions;
  cosineOptions.sampling = BtfSampling::Cosine;
  BtfMaterial cosine(glossy().lpca, cosineOptions), data(glossy().lpca);
  ShadingPoint sp = at(0.2f, 0.3f);  // the alpha 0.15 patch
  for (Vec3 wo : {fromAngles(10, 20), fromAngles(45, 160)}) {
    double truth = albedoQuadrature(data, sp, wo);
    double variance[2];
    int which = 0;
    for (const BtfMaterial* m : {&cosine, &data}) {
      dome::Rng rng(21);
      const int n = 40000;
      double sum = 0, sum2 = 0;
      for (int i = 0; i < n; ++i) {
        auto s = m->sample(sp, wo, Vec2(rng.uniformFloat(), rng.uniformFloat()), rng.uniformFloat());
        double x = s ? double(s->value.mean()) : 0.0;
        sum += x, sum2 += x * x;
      }
      double mean = sum / n, var = sum2 / n - mean * mean;
      EXPECT_NEAR(mean, truth, 4 * std::sqrt(var / n) + 1e-3 * truth) << (which ? "data" : "cosine");
      variance[which++] = var;
    }
    EXPECT_LT(variance[1], 0.5 * variance[0]) << "cosine " << variance[0] << " data " << variance[1];
  }
}

TEST(BtfMaterial, RefusesBadOptions) {
  BtfMaterialOptions o;
  o.cosineFraction = 1.5f;
  EXPECT_THROW(BtfMaterial(glossy().raw, o), dome::InputError);
  o = {};
  o.grid = 0;
  EXPECT_THROW(BtfMaterial(glossy().lpca, o), dome::InputError);
}

// A raw BTF with missing entries renders once completed (the header flag),
// and is refused, naming the file, while it is not.
TEST(BtfMaterial, LoadsCompletedRawBtfAndRefusesIncompleteOne) {
  dome::test::TempDir dir;
  DirectionLayout layout = bonnLayout(2);
  Btf btf = analyticBtf(2, 2, layout, layout, [](size_t) {
    AnalyticMaterial m;
    m.kd = Eigen::Vector3f(0.4f, 0.3f, 0.2f);
    return m;
  });
  btf.missing.assign(btf.texelCount() * btf.entriesPerTexel(), 0);
  for (size_t t = 0; t < btf.texelCount(); ++t) btf.missing[btf.entryIndex(t, 1, 2)] = 1;
  writeBtf(dir / "holes.btf", btf);
  try {
    loadBtfMaterial(dir / "holes.btf");
    ADD_FAILURE() << "an incomplete raw BTF was accepted";
  } catch (const dome::InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "holes.btf").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not completed"), std::string::npos) << e.what();
  }
  Btf filled = btf;
  CompletionOptions o;
  o.method = CompletionMethod::Mean;
  completeBtf(filled, o);
  writeBtf(dir / "filled.btf", filled);
  BtfMaterialOptions cosine;
  cosine.sampling = BtfSampling::Cosine;
  auto m = loadBtfMaterial(dir / "filled.btf", cosine);
  // At a texel centre and sample directions: the stored (present or completed) value.
  ShadingPoint sp = at(0.25f, 0.25f);
  for (size_t l : {size_t(0), size_t(2)}) {
    Eigen::Vector3f want = filled.rgb(0, 1, l);
    Eigen::Vector3f got = m->evaluate(sp, layout.directions[1], layout.directions[l]).matrix();
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-3f) << l;
  }
  // And through the scene file's material type.
  registerBtfMaterialType();
  nlohmann::json j = {{"type", "btf"}, {"file", "filled.btf"}, {"texel_filter", "dominant"}};
  EXPECT_NE(dome::render::materialFromJson(j, dir.path(), "scene"), nullptr);
  j["file"] = "holes.btf";
  EXPECT_THROW(dome::render::materialFromJson(j, dir.path(), "scene"), dome::InputError);
  j["texel_filter"] = "nearest";
  EXPECT_THROW(dome::render::materialFromJson(j, dir.path(), "scene"), dome::InputError);
  j["file"] = "filled.btf", j["texel_filter"] = "stochastic", j["direction_filter"] = "stochastic";
  EXPECT_NE(dome::render::materialFromJson(j, dir.path(), "scene"), nullptr);
  j["direction_filter"] = "nearest";
  EXPECT_THROW(dome::render::materialFromJson(j, dir.path(), "scene"), dome::InputError);
}

// The material hands the shading point's filterSample to the stochastic
// filters: over strata of it, its mean value is the blended material's.
TEST(BtfMaterial, StochasticFiltersAverageToTheBlend) {
  BtfMaterialOptions stochastic;
  stochastic.texelFilter = LpcaEvaluator::TexelFilter::Stochastic;
  stochastic.directionFilter = LpcaEvaluator::DirectionFilter::Stochastic;
  BtfMaterial blended(glossy().lpca), drawn(glossy().lpca, stochastic);
  const Vec3 wo = fromAngles(35, 20), wi = fromAngles(50, 200);
  ShadingPoint sp = at(0.37f, 0.61f);
  const RGB want = blended.evaluate(sp, wo, wi);
  const int strata = 4096;
  RGB sum = RGB::Zero(), lo = RGB::Constant(1e30f), hi = -lo;
  std::set<float> values;
  for (int s = 0; s < strata; ++s) {
    sp.filterSample = (float(s) + 0.5f) / float(strata);
    RGB x = drawn.evaluate(sp, wo, wi);
    sum += x, lo = lo.min(x), hi = hi.max(x);
    values.insert(x[0]);
  }
  EXPECT_GT(values.size(), 4u);  // it did draw
  // A step function of at most 36 steps: midpoint error <= 36 range / N.
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(sum[ch] / strata, want[ch], 36 * (hi[ch] - lo[ch]) / strata + 1e-4f * (1 + want[ch])) << ch;
  EXPECT_EQ(drawn.albedo(sp)[0], blended.albedo(sp)[0]);  // the AOV stays blended
}
