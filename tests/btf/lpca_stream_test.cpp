#include "dome/btf/lpca_stream.h"

#include "dome/btf/codec.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

using namespace dome::btf;

namespace {
Btf streamSynthetic() {
  SyntheticBtfSpec spec;
  spec.width = 7, spec.height = 5;
  spec.lights = spec.views = bonnLayout(3);
  spec.seed = 4;
  return syntheticBtf(spec);
}

LpcaOptions smallOptions() {
  LpcaOptions o;
  o.clusters = 3;
  o.components = 3;
  o.maxIterations = 10;
  o.seed = 5;
  return o;
}

// The in-memory computation the streaming one must reproduce: fitLpca on the
// sampled rows, then every row encoded with that model.
struct InMemory {
  LpcaResult fit;
  std::vector<int32_t> assignment;
  Eigen::MatrixXf coefficients;
  double rmse = 0;
};
InMemory inMemory(const Btf& btf, size_t samples, const LpcaOptions& o) {
  RowMatrixXf rows = texelMatrix(btf);
  std::vector<size_t> pick = strideSample(btf.texelCount(), samples);
  RowMatrixXf fitRows(Eigen::Index(pick.size()), rows.cols());
  for (size_t i = 0; i < pick.size(); ++i) fitRows.row(Eigen::Index(i)) = rows.row(Eigen::Index(pick[i]));
  InMemory m;
  m.fit = fitLpca(fitRows, o);
  std::vector<double> err = encodeWithModel(m.fit.model, rows, m.assignment, m.coefficients);
  double sum = 0;
  for (double e : err) sum += e;
  m.rmse = std::sqrt(sum / double(rows.size()));
  return m;
}
}  // namespace

TEST(StrideSample, IsEvenSortedAndDistinct) {
  EXPECT_EQ(strideSample(10, 20).size(), 10u);
  std::vector<size_t> s = strideSample(100, 7);
  ASSERT_EQ(s.size(), 7u);
  EXPECT_EQ(s.front(), 0u);
  for (size_t i = 1; i < s.size(); ++i) EXPECT_GT(s[i], s[i - 1]);
  EXPECT_LT(s.back(), 100u);
}

// Tiny chunks (and chunk sizes that do not divide the atlas) give the in-memory result.
TEST(LpcaStream, TinyChunksEqualTheInMemoryResult) {
  dome::test::TempDir dir;
  Btf btf = streamSynthetic();
  writeBtf(dir / "in.btf", btf);
  for (size_t samples : {size_t(1000), size_t(16)}) {
    InMemory ref = inMemory(btf, samples, smallOptions());
    for (size_t chunk : {size_t(1), size_t(4), size_t(1000)}) {
      StreamingLpcaOptions o;
      o.lpca = smallOptions();
      o.sampleTexels = samples;
      o.chunkTexels = chunk;
      std::filesystem::path out = dir / ("out-" + std::to_string(samples) + "-" + std::to_string(chunk) + ".btf");
      StreamingLpcaReport r = compressLpcaStreaming(dir / "in.btf", out, o);
      EXPECT_EQ(r.texels, btf.texelCount());
      EXPECT_EQ(r.sampled, std::min<size_t>(samples, btf.texelCount()));
      EXPECT_EQ(r.chunks, (btf.texelCount() + chunk - 1) / chunk);
      CompressedBtf c = readCompressedBtf(out);
      EXPECT_EQ(c.codec, "lpca");
      EXPECT_EQ(r.sizeBytes, c.sizeBytes());
      LpcaCompressed got = lpcaFromCompressed(c);
      // The model is the same fit on the same rows: bit-identical.
      EXPECT_EQ(got.model.means, ref.fit.model.means);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(got.model.bases[size_t(k)], ref.fit.model.bases[size_t(k)]);
      EXPECT_EQ(got.assignment, ref.assignment);
      // Projections of a few rows at a time round differently from one big product.
      EXPECT_LT((got.coefficients - ref.coefficients).cwiseAbs().maxCoeff(), 1e-5f * (1 + ref.coefficients.cwiseAbs().maxCoeff()));
      EXPECT_NEAR(r.rmse, ref.rmse, 1e-4 * ref.rmse + 1e-12);
      // And it decodes as any LPCA file, to the stated error.
      EXPECT_NEAR(compareBtf(btf, decodeCompressed(c)).rmse, r.rmse, 0.02 * r.rmse + 2e-4);
    }
  }
}

TEST(LpcaStream, HalfStorageStaysCloseAndMissingEntriesAreRefused) {
  dome::test::TempDir dir;
  Btf btf = streamSynthetic();
  writeBtf(dir / "in.btf", btf);
  StreamingLpcaOptions o;
  o.lpca = smallOptions();
  o.chunkTexels = 6;
  StreamingLpcaReport full = compressLpcaStreaming(dir / "in.btf", dir / "f.btf", o);
  o.half = true;
  StreamingLpcaReport half = compressLpcaStreaming(dir / "in.btf", dir / "h.btf", o);
  EXPECT_LT(half.sizeBytes, full.sizeBytes * 0.6);
  double decoded = compareBtf(btf, decodeCompressed(readCompressedBtf(dir / "h.btf"))).rmse;
  EXPECT_NEAR(decoded, half.rmse, 0.02 * half.rmse + 2e-4);
  EXPECT_LT(half.rmse, full.rmse * 1.1 + 1e-4);
  hideEntries(btf, HidePattern::Random, 0.2, 0.5, 3);
  writeBtf(dir / "missing.btf", btf);
  EXPECT_THROW(compressLpcaStreaming(dir / "missing.btf", dir / "m.btf", o), dome::InputError);
}
