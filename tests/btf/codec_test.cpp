#include "dome/btf/codec.h"
#include "dome/btf/linalg.h"
#include "dome/btf/synthetic.h"
#include "btf/small_synthetic.h"
#include "dome/datasets/error.h"
#include "support/temp_dir.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

using namespace dome::btf;
using nlohmann::json;

namespace {

// RMSE of the best rank-c approximation of the centred rows (Eckart-Young).
double optimalPcaRmse(const RowMatrixXf& x, int c) {
  Eigen::MatrixXd centred = x.cast<double>();
  centred.rowwise() -= centred.colwise().mean();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(centred);
  double tail = svd.singularValues().tail(svd.singularValues().size() - c).squaredNorm();
  return std::sqrt(tail / double(x.size()));
}

double roundTripRmse(const Btf& btf, const std::string& codec, const json& params, CompressedBtf* out = nullptr) {
  auto c = makeCodec(codec, params);
  CompressedBtf encoded = c->encode(btf);
  Btf decoded = c->decode(encoded);
  if (out) *out = encoded;
  return compareBtf(btf, decoded).rmse;
}

}  // namespace

TEST(Codec, RandomizedSvdMatchesExactSvd) {
  Btf btf = dome::test::smallSyntheticBtf(8, 3, 1);
  RowMatrixXf x = texelMatrix(btf);
  TruncatedSvd svd = randomizedSvd(x, 6, 10, 2, 3);
  Eigen::BDCSVD<Eigen::MatrixXd> exact(x.cast<double>());
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(svd.singular[k], exact.singularValues()[k], 1e-3 * exact.singularValues()[0]);
  EXPECT_LT((svd.basis.transpose() * svd.basis - Eigen::MatrixXf::Identity(6, 6)).norm(), 1e-4f);
}

// Stated errors: pca within 2% of the optimal rank-C error (plus half rounding);
// perview and lpca with as many parameters per texel at most that; fmf of
// rank-1 colour data exact up to half rounding; analytic exact on analytic data.
TEST(Codec, PcaIsWithinTwoPercentOfOptimal) {
  Btf btf = dome::test::smallSyntheticBtf(12, 3, 2);
  RowMatrixXf x = texelMatrix(btf);
  double optimal = optimalPcaRmse(x, 6);
  double got = roundTripRmse(btf, "pca", {{"components", 6}});
  EXPECT_LT(got, 1.02 * optimal + 2e-4) << optimal;
}

TEST(Codec, LpcaAndPerViewBeatGlobalPca) {
  Btf btf = dome::test::smallSyntheticBtf(12, 3, 3);
  double pca = roundTripRmse(btf, "pca", {{"components", 4}});
  CompressedBtf lpcaC;
  double lpca = roundTripRmse(btf, "lpca", {{"clusters", 4}, {"components", 4}}, &lpcaC);
  double perview = roundTripRmse(btf, "perview", {{"components", 4}});
  EXPECT_LT(lpca, pca);
  EXPECT_LT(perview, pca);
  // The stored size is what the arrays hold.
  size_t d = btf.dimension(), n = btf.texelCount();
  EXPECT_EQ(lpcaC.sizeBytes(), 4 * (4 * d + 4 * 4 * d + n + n * 4) + 4 * 3 * (btf.lightCount() + btf.viewCount()));
  // More components never hurt.
  EXPECT_LT(roundTripRmse(btf, "pca", {{"components", 12}}), pca);
}

TEST(Codec, FmfIsExactOnSeparableData) {
  // Each texel = albedo(t) * shape(v, l): rank 1 in every decorrelated channel.
  DirectionLayout layout = bonnLayout(3);
  Btf btf = makeBtf(6, 6, layout, layout);
  for (size_t t = 0; t < btf.texelCount(); ++t)
    for (size_t v = 0; v < btf.viewCount(); ++v)
      for (size_t l = 0; l < btf.lightCount(); ++l) {
        float shape = 0.2f + layout.directions[l].z() * layout.directions[v].z();
        btf.setRgb(t, v, l, shape * Eigen::Vector3f(0.5f, 0.3f + 0.01f * float(t % 5), 0.2f));
      }
  // Log luminance of a product is a sum: rank 2 (log albedo + log shape); chroma ratios rank 1.
  double rmse = roundTripRmse(btf, "fmf", {{"components", 2}, {"chroma_components", 1}});
  EXPECT_LT(rmse, 2e-3);
  EXPECT_GT(roundTripRmse(btf, "fmf", {{"components", 1}, {"chroma_components", 1}}), 2 * rmse);
}

TEST(Codec, ColourModelsInvert) {
  Eigen::Vector3f rgb(0.3f, 0.5f, 0.1f);
  for (int model : {0, 1, 11, 12}) EXPECT_LT((undecorrelate(model, decorrelate(model, rgb, 1e-5f), 1e-5f) - rgb).norm(), 1e-5f) << model;
}

TEST(Codec, AnalyticRecoversAnalyticMaterial) {
  DirectionLayout layout = bonnLayout(4);
  AnalyticMaterial m;
  m.kd = Eigen::Vector3f(0.6f, 0.4f, 0.2f);
  m.ks = Eigen::Vector3f(0.3f, 0.25f, 0.2f);
  m.alphaX = 0.25f;
  m.alphaY = 0.5f;
  Btf btf = analyticBtf(2, 1, layout, layout, [&](size_t) { return m; });
  CompressedBtf c;
  double rmse = roundTripRmse(btf, "analytic", {{"max_entries", 4000}}, &c);
  EXPECT_LT(rmse, 1e-3);
  std::vector<float> p = c.arrays.at("analytic_params").toFloats();
  EXPECT_NEAR(p[0], 0.6f, 0.01f);
  EXPECT_NEAR(p[6], 0.25f, 0.01f);
  EXPECT_NEAR(p[7], 0.5f, 0.01f);
}

TEST(Codec, HalfStorageHalvesTheSize) {
  Btf btf = dome::test::smallSyntheticBtf(8, 3, 4);
  CompressedBtf f32, f16;
  double a = roundTripRmse(btf, "pca", {{"components", 4}}, &f32);
  double b = roundTripRmse(btf, "pca", {{"components", 4}, {"half", true}}, &f16);
  size_t dirs = 12 * (btf.lightCount() + btf.viewCount());
  EXPECT_EQ(f16.sizeBytes() - dirs, (f32.sizeBytes() - dirs) / 2);
  EXPECT_LT(b, a + 2e-3);
}

TEST(Codec, CompressedFilesDecodeAfterReading) {
  dome::test::TempDir dir;
  Btf btf = dome::test::smallSyntheticBtf(6, 3, 5);
  for (std::string name : {"lpca", "pca", "perview", "fmf"}) {
    auto codec = makeCodec(name, {{"components", 3}, {"clusters", 2}});
    CompressedBtf c = codec->encode(btf);
    writeCompressedBtf(dir / (name + ".btf"), c);
    Btf a = codec->decode(c), b = decodeCompressed(readCompressedBtf(dir / (name + ".btf")));
    EXPECT_EQ(a.values, b.values) << name;
  }
  EXPECT_THROW(makeCodec("nope"), dome::InputError);
}
