#include "dome/btf/lpca_evaluator.h"

#include "dome/btf/btf_eval.h"
#include "dome/btf/codec.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <gtest/gtest.h>

using namespace dome::btf;

namespace {
struct Fixture {
  Btf btf;
  CompressedBtf compressed;
  LpcaCompressed lpca;
  Btf decoded;
};
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    SyntheticBtfSpec spec;
    spec.width = 6, spec.height = 5;
    spec.lights = spec.views = bonnLayout(4);
    f.btf = syntheticBtf(spec);
    f.compressed = makeCodec("lpca", {{"clusters", 3}, {"components", 4}, {"max_iterations", 8}})->encode(f.btf);
    f.lpca = lpcaFromCompressed(f.compressed);
    f.decoded = decodeCompressed(f.compressed);
    return f;
  }();
  return f;
}
Eigen::Vector3f randomDirection(dome::Rng& rng) {
  float z = 0.05f + 0.95f * rng.uniformFloat(), phi = 6.2831853f * rng.uniformFloat(), r = std::sqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}
}  // namespace

// At the sample directions the decode is the codec's own decode (float rows).
TEST(LpcaEvaluator, EntriesAreTheDecodedRows) {
  const Fixture& f = fixture();
  LpcaEvaluator eval(f.compressed, LpcaEvaluator::Storage::Float);
  EXPECT_EQ(eval.clusters(), 3);
  EXPECT_EQ(eval.components(), 4);
  RowMatrixXf rows = decodeLpca(f.lpca.model, f.lpca.assignment, f.lpca.coefficients);
  const size_t nl = f.btf.lightCount();
  for (size_t t = 0; t < f.btf.texelCount(); ++t)
    for (size_t v = 0; v < f.btf.viewCount(); v += 3)
      for (size_t l = 0; l < nl; ++l) {
        Eigen::Vector3f e = eval.entry(t, v, l);
        Eigen::Vector3f at = eval.evaluateTexel(t, f.btf.lights.directions[l], f.btf.views.directions[v]);
        for (int ch = 0; ch < 3; ++ch) {
          float want = rows(Eigen::Index(t), Eigen::Index(3 * (v * nl + l)) + ch);
          ASSERT_NEAR(e[ch], want, 1e-5f * (1 + std::abs(want)));
          ASSERT_NEAR(at[ch], want, 1e-4f * (1 + std::abs(want)));
        }
      }
}

// Anywhere else it is BtfEvaluator on the decoded BTF (which stores halves).
TEST(LpcaEvaluator, InterpolatesAsTheRawEvaluator) {
  const Fixture& f = fixture();
  LpcaEvaluator eval(f.lpca.model, f.lpca.assignment, f.lpca.coefficients, f.btf.width, f.btf.height, f.btf.lights,
                     f.btf.views, LpcaEvaluator::Storage::Float);
  BtfEvaluator raw(f.decoded, false);
  dome::Rng rng(9);
  double maxValue = 0, maxDiff = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat() * 1.1f - 0.05f, rng.uniformFloat() * 1.1f - 0.05f);
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    Eigen::Vector3f a = eval.evaluate(uv, l, v), b = raw.evaluate(uv, l, v);
    maxValue = std::max(maxValue, double(b.cwiseAbs().maxCoeff()));
    maxDiff = std::max(maxDiff, double((a - b).cwiseAbs().maxCoeff()) / (1e-3 + b.cwiseAbs().maxCoeff()));
  }
  EXPECT_GT(maxValue, 0.0);
  EXPECT_LT(maxDiff, 2e-3);  // half rounding of the decoded values
}

// Half storage of the model (the renderer's default): the decode of the
// rounded model, within half precision of the float decode.
TEST(LpcaEvaluator, HalfStorageIsWithinHalfPrecision) {
  const Fixture& f = fixture();
  LpcaEvaluator exact(f.compressed, LpcaEvaluator::Storage::Float), half(f.compressed);
  EXPECT_LT(half.memoryBytes(), exact.memoryBytes());
  dome::Rng rng(10);
  double maxValue = 0, maxDiff = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat(), rng.uniformFloat());
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    Eigen::Vector3f a = half.evaluate(uv, l, v), b = exact.evaluate(uv, l, v);
    maxValue = std::max(maxValue, double(b.cwiseAbs().maxCoeff()));
    maxDiff = std::max(maxDiff, double((a - b).cwiseAbs().maxCoeff()));
  }
  // Mean and basis terms each rounded to 11 bits, coefficients exact.
  EXPECT_LT(maxDiff, 2e-3 * maxValue);
  for (size_t t = 0; t < f.btf.texelCount(); t += 7)
    EXPECT_NEAR(half.entry(t, 2, 3).x(), exact.entry(t, 2, 3).x(), 2e-3 * maxValue);
}

TEST(LpcaEvaluator, RefusesOtherCodecsAndBadArrays) {
  const Fixture& f = fixture();
  CompressedBtf pca = makeCodec("pca", {{"components", 2}})->encode(f.btf);
  EXPECT_THROW(LpcaEvaluator{pca}, dome::InputError);
  CompressedBtf bad = f.compressed;
  bad.arrays.erase("lpca_coeffs");
  EXPECT_THROW(LpcaEvaluator{bad}, dome::InputError);
}
