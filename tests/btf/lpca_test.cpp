#include "dome/btf/lpca.h"
#include "dome/btf/synthetic.h"
#include "btf/small_synthetic.h"
#include "dome/datasets/random.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <omp.h>

#include <map>

using namespace dome::btf;

namespace {

struct Subspaces {
  RowMatrixXf x;
  std::vector<int> label;
  std::vector<Eigen::VectorXf> means;
  std::vector<Eigen::MatrixXf> bases;
};

// N vectors drawn from K affine subspaces of dimension C in R^D (plus noise).
Subspaces drawSubspaces(int k, int c, int d, int perCluster, float noise, uint64_t seed) {
  dome::Rng rng(seed);
  auto gauss = [&] {
    double u1 = std::max(1e-12, rng.uniformDouble()), u2 = rng.uniformDouble();
    return float(std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2));
  };
  Subspaces s;
  s.x.resize(k * perCluster, d);
  for (int i = 0; i < k; ++i) {
    Eigen::VectorXf mean(d);
    for (int j = 0; j < d; ++j) mean[j] = 4 * gauss();
    Eigen::MatrixXf b(d, c);
    for (int j = 0; j < d; ++j)
      for (int q = 0; q < c; ++q) b(j, q) = gauss();
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(b);
    b = qr.householderQ() * Eigen::MatrixXf::Identity(d, c);
    s.means.push_back(mean);
    s.bases.push_back(b);
    for (int p = 0; p < perCluster; ++p) {
      Eigen::VectorXf coeff(c), n(d);
      for (int q = 0; q < c; ++q) coeff[q] = 3 * gauss();
      for (int j = 0; j < d; ++j) n[j] = noise * gauss();
      s.x.row(i * perCluster + p) = (mean + b * coeff + n).transpose();
      s.label.push_back(i);
    }
  }
  return s;
}

}  // namespace

TEST(Lpca, RecoversKnownSubspaces) {
  const int k = 4, c = 3, d = 80;
  Subspaces s = drawSubspaces(k, c, d, 100, 1e-4f, 7);
  for (bool plain : {false, true}) {
    LpcaOptions options;
    options.clusters = k;
    options.components = c;
    options.seed = 3;
    LpcaResult r = plain ? fitLpcaPlain(s.x, options) : fitLpca(s.x, options);
    // Every true cluster maps to exactly one found cluster.
    std::map<int, int> found;
    for (size_t i = 0; i < s.label.size(); ++i) {
      auto it = found.emplace(s.label[i], r.assignment[i]).first;
      ASSERT_EQ(it->second, r.assignment[i]) << "vector " << i << (plain ? " (plain)" : " (fast)");
    }
    ASSERT_EQ(found.size(), size_t(k));
    for (const auto& [truth, cluster] : found) {
      // The found basis spans the true one; the found mean lies on the true affine subspace.
      const Eigen::MatrixXf& b = r.model.bases[size_t(cluster)];
      const Eigen::MatrixXf& t = s.bases[size_t(truth)];
      Eigen::MatrixXf outside = b - t * (t.transpose() * b);
      EXPECT_LT(outside.norm(), 1e-3f);
      Eigen::VectorXf offset = r.model.means.row(cluster).transpose() - s.means[size_t(truth)];
      EXPECT_LT((offset - t * (t.transpose() * offset)).norm(), 1e-3f);
    }
    EXPECT_LT(r.rmse, 2e-4);
  }
}

TEST(Lpca, ErrorNeverRisesOverIterations) {
  Btf btf = dome::test::smallSyntheticBtf(12, 3, 5);
  RowMatrixXf x = texelMatrix(btf);
  for (bool plain : {false, true}) {
    LpcaOptions options;
    options.clusters = 5;
    options.components = 2;
    options.tolerance = 0;
    options.maxIterations = 12;
    options.seed = 9;
    LpcaResult r = plain ? fitLpcaPlain(x, options) : fitLpca(x, options);
    ASSERT_GE(r.rmsePerIteration.size(), 2u);
    for (size_t i = 1; i < r.rmsePerIteration.size(); ++i)
      EXPECT_LE(r.rmsePerIteration[i], r.rmsePerIteration[i - 1] * (1 + 1e-6)) << "iteration " << i << (plain ? " plain" : " fast");
    // The final, exactly measured error is no worse than the last iteration's.
    EXPECT_LE(r.rmse, r.rmsePerIteration.back() * (1 + 1e-4));
  }
}

TEST(Lpca, FullRankReductionConvergesToThePlainResult) {
  // With the reduced rank equal to the data's rank, the reduced problem is
  // the full one in rotated coordinates: same assignment, same error.
  Btf btf = dome::test::smallSyntheticBtf(10, 3, 2);
  RowMatrixXf x = texelMatrix(btf);
  LpcaOptions options;
  options.clusters = 4;
  options.components = 3;
  options.seed = 4;
  options.reducedRank = int(x.rows());
  options.powerIterations = 2;
  LpcaResult fast = fitLpca(x, options), plain = fitLpcaPlain(x, options);
  size_t differ = 0;
  for (size_t i = 0; i < fast.assignment.size(); ++i) differ += fast.assignment[i] != plain.assignment[i];
  EXPECT_LE(differ, fast.assignment.size() / 100);
  EXPECT_NEAR(fast.rmse, plain.rmse, 1e-3 * plain.rmse);
}

TEST(Lpca, DeterministicRegardlessOfThreads) {
  Btf btf = dome::test::smallSyntheticBtf(16, 3, 8);
  RowMatrixXf x = texelMatrix(btf);
  LpcaOptions options;
  options.clusters = 6;
  options.components = 3;
  options.seed = 12;
  int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  LpcaResult one = fitLpca(x, options);
  omp_set_num_threads(3);
  LpcaResult three = fitLpca(x, options);
  omp_set_num_threads(saved);
  EXPECT_EQ(one.assignment, three.assignment);
  EXPECT_EQ(one.rmsePerIteration, three.rmsePerIteration);
  EXPECT_TRUE(one.model.means == three.model.means);
  EXPECT_TRUE(one.coefficients == three.coefficients);
}

TEST(Lpca, EncodeWithModelMatchesFit) {
  Subspaces s = drawSubspaces(3, 2, 40, 50, 1e-3f, 21);
  LpcaOptions options;
  options.clusters = 3;
  options.components = 2;
  LpcaResult r = fitLpca(s.x, options);
  std::vector<int32_t> assignment;
  Eigen::MatrixXf coeffs;
  encodeWithModel(r.model, s.x, assignment, coeffs);
  EXPECT_EQ(assignment, r.assignment);
  RowMatrixXf decoded = decodeLpca(r.model, assignment, coeffs);
  EXPECT_NEAR(std::sqrt((decoded - s.x).squaredNorm() / double(s.x.size())), r.rmse, 1e-5);
}
