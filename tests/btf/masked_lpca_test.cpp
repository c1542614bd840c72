#include "dome/btf/masked_lpca.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

using namespace dome::btf;

namespace {

// Rows in a random C-dimensional affine subspace of R^D.
RowMatrixXf subspaceRows(int rows, int dims, int components, uint64_t seed, Eigen::MatrixXf* basis) {
  dome::Rng rng(seed);
  Eigen::MatrixXf b(dims, components);
  Eigen::VectorXf mean(dims);
  for (int d = 0; d < dims; ++d) {
    mean[d] = 0.3f + 0.2f * rng.uniformFloat();
    for (int c = 0; c < components; ++c) b(d, c) = rng.uniformFloat() - 0.5f;
  }
  RowMatrixXf x(rows, dims);
  for (int i = 0; i < rows; ++i) {
    Eigen::VectorXf z(components);
    for (int c = 0; c < components; ++c) z[c] = 2 * rng.uniformFloat() - 1;
    x.row(i) = (mean + b * z).transpose();
  }
  if (basis) *basis = b;
  return x;
}

}  // namespace

TEST(MaskedLpca, RecoversASubspaceFromRowsThatEachMissMost) {
  const DirectionLayout layout = bonnLayout(3);  // 19 x 19 entries
  const int e = int(layout.size() * layout.size()), d = 3 * e, c = 3;
  Eigen::MatrixXf basis;
  RowMatrixXf truth = subspaceRows(200, d, c, 7, &basis), rows = truth;
  std::vector<uint8_t> present(size_t(200 * e));
  dome::Rng rng(3);
  for (auto& p : present) p = rng.uniformFloat() < 0.15f;  // 85% missing in every row
  for (int i = 0; i < 200; ++i)
    for (int x = 0; x < e; ++x)
      if (!present[size_t(i * e + x)]) rows.row(i).segment<3>(3 * x).setConstant(-5);
  MaskedLpcaOptions options;
  options.clusters = 1;
  options.components = c;
  options.ridge = 1e-9;
  options.iterations = 200;
  options.tolerance = 1e-9;
  MaskedLpcaResult fit = fitMaskedLpca(rows, present, layout, layout, options);
  // The fitted basis spans the true one: every true column is in its span.
  const Eigen::MatrixXf& q = fit.global.bases[0];
  for (int k = 0; k < c; ++k) {
    Eigen::VectorXf col = basis.col(k);
    EXPECT_LT((col - q * (q.transpose() * col)).norm() / col.norm(), 1e-3) << "column " << k;
  }
  // The rows' missing entries are imputed.
  EXPECT_LT((rows - truth).cwiseAbs().maxCoeff(), 1e-3f);
  EXPECT_LT(fit.presentRmse, 1e-5);
  // The error over the present entries never rises from round to round (but
  // for float rounding once it is down there).
  for (size_t r = 1; r < size_t(fit.globalRounds); ++r)
    EXPECT_LE(fit.rmsePerRound[r], fit.rmsePerRound[r - 1] * (1 + 1e-6) + 1e-7) << "round " << r;
}

// An entry no row has takes its nearest observed entry's model: on rows that
// are constant over the entries, exactly that constant.
TEST(MaskedLpca, AnEntryNoRowHasFollowsItsNearestObservedEntry) {
  const DirectionLayout layout = bonnLayout(2);  // 7 x 7 entries
  const int e = 49, rows = 40;
  RowMatrixXf x(rows, 3 * e);
  dome::Rng rng(5);
  std::vector<float> level(rows);
  for (int i = 0; i < rows; ++i) {
    level[size_t(i)] = 0.1f + rng.uniformFloat();
    x.row(i).setConstant(level[size_t(i)]);
  }
  std::vector<uint8_t> present(size_t(rows * e), 1);
  const int never = 3 * 7 + 5;  // view 3, light 5: missing everywhere
  for (int i = 0; i < rows; ++i) present[size_t(i * e + never)] = 0, x.row(i).segment<3>(3 * never).setZero();
  MaskedLpcaOptions options;
  options.clusters = 1;
  options.components = 1;
  options.ridge = 1e-9;
  MaskedLpcaResult fit = fitMaskedLpca(x, present, layout, layout, options);
  EXPECT_EQ(fit.neverObservedDimensions, 3u);
  for (int i = 0; i < rows; ++i)
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(x(i, 3 * never + ch), level[size_t(i)], 1e-4) << "row " << i;
}

TEST(MaskedLpca, TooFewRowsWithDataAreRefused) {
  const DirectionLayout layout = bonnLayout(1);
  RowMatrixXf x = RowMatrixXf::Ones(3, 3);
  std::vector<uint8_t> present = {1, 0, 0};
  MaskedLpcaOptions options;
  options.components = 2;
  EXPECT_THROW(fitMaskedLpca(x, present, layout, layout, options), dome::InputError);
}
