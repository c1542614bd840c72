#include "dome/btf/completion.h"
#include "dome/btf/btf_file.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "support/temp_dir.h"

using namespace dome::btf;

namespace {

// A BTF whose texels lie exactly in K affine subspaces of dimension C
// (values rounded to half, so they lie in them up to half precision).
Btf subspaceBtf(int k, int c, int width, int height, uint64_t seed, LpcaModel* truth) {
  DirectionLayout layout = bonnLayout(3);
  Btf btf = makeBtf(width, height, layout, layout);
  Eigen::Index d = Eigen::Index(btf.dimension());
  dome::Rng rng(seed);
  LpcaModel model;
  model.means.resize(k, d);
  for (int i = 0; i < k; ++i) {
    Eigen::MatrixXf b(d, c);
    for (Eigen::Index j = 0; j < d; ++j) {
      model.means(i, j) = 0.5f + 0.4f * rng.uniformFloat();
      for (int q = 0; q < c; ++q) b(j, q) = rng.uniformFloat() - 0.5f;
    }
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(b);
    model.bases.push_back(qr.householderQ() * Eigen::MatrixXf::Identity(d, c));
  }
  RowMatrixXf x(Eigen::Index(btf.texelCount()), d);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    int cluster = int(t % k);
    Eigen::VectorXf coeff(c);
    for (int q = 0; q < c; ++q) coeff[q] = 2 * rng.uniformFloat() - 1;
    x.row(t) = model.means.row(cluster) + (model.bases[size_t(cluster)] * coeff).transpose();
  }
  setTexels(btf, x);
  if (truth) *truth = model;
  return btf;
}

double hiddenRmse(const Btf& truth, const Btf& completed, const std::vector<uint8_t>& hidden) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < hidden.size(); ++i)
    if (hidden[i])
      for (int c = 0; c < 3; ++c) {
        double d = halfToFloat(truth.values[3 * i + size_t(c)]) - halfToFloat(completed.values[3 * i + size_t(c)]);
        sum += d * d;
        ++n;
      }
  return std::sqrt(sum / double(std::max<size_t>(1, n)));
}

}  // namespace

TEST(Completion, VectorInSubspaceIsCompletedExactly) {
  LpcaModel model;
  Btf btf = subspaceBtf(3, 4, 1, 3, 17, &model);
  size_t e = btf.entriesPerTexel();
  dome::Rng rng(2);
  for (size_t t = 0; t < 3; ++t) {
    RowMatrixXf row = texelMatrix(btf, t, 1);
    std::vector<uint8_t> present(e);
    for (size_t i = 0; i < e; ++i) present[i] = rng.uniformFloat() > 0.6f;  // 60% hidden
    RowMatrixXf damaged = row;
    for (size_t i = 0; i < e; ++i)
      if (!present[i]) damaged.row(0).segment<3>(Eigen::Index(3 * i)).setConstant(-7);
    int cluster = completeVector(model, present, 1e-8, damaged.data());
    EXPECT_EQ(cluster, int(t % 3));
    // Exact up to the half rounding of the stored values and the ridge.
    EXPECT_LT((damaged - row).cwiseAbs().maxCoeff(), 2e-3f);
  }
}

TEST(Completion, LpcaCompletesHiddenEntriesOfSubspaceTexels) {
  for (CompletionMethod method : {CompletionMethod::Paper, CompletionMethod::MaskedLpca}) {
  SCOPED_TRACE(completionMethodName(method));
  Btf truth = subspaceBtf(3, 3, 12, 12, 5, nullptr);
  Btf btf = truth;
  hideEntries(btf, HidePattern::Cones, 0.4, 0.5, 9);
  std::vector<uint8_t> hidden = btf.missing;
  ASSERT_GT(btf.missingCount(), 0u);
  CompletionOptions options;
  options.method = method;
  options.lpca.clusters = 3;
  options.lpca.components = 3;
  options.ridge = 1e-7;
  CompletionReport report = completeBtf(btf, options);
  EXPECT_GT(report.incompleteTexels, 0u);
  EXPECT_TRUE(report.tooFewTexels.empty());
  EXPECT_LT(hiddenRmse(truth, btf, hidden), 2e-3);
  // Present entries untouched, mask kept.
  for (size_t i = 0; i < hidden.size(); ++i)
    if (!hidden[i]) {
      ASSERT_EQ(btf.values[3 * i], truth.values[3 * i]);
    }
  EXPECT_EQ(btf.missing, hidden);
  // The baselines are far worse on the same entries.
  for (const char* method : {"zero", "mean", "nearest"}) {
    Btf other = truth;
    other.missing = hidden;
    CompletionOptions o;
    o.method = completionMethodFromName(method);
    completeBtf(other, o);
    EXPECT_GT(hiddenRmse(truth, other, hidden), 10 * hiddenRmse(truth, btf, hidden)) << method;
  }
  }
}

TEST(Completion, BaselinesFillAsDefined) {
  DirectionLayout layout = bonnLayout(2);
  Btf btf = makeBtf(1, 1, layout, layout);
  size_t e = btf.entriesPerTexel();
  btf.missing.assign(e, 0);
  for (size_t v = 0; v < btf.viewCount(); ++v)
    for (size_t l = 0; l < btf.lightCount(); ++l) btf.setRgb(0, v, l, Eigen::Vector3f(float(v), float(l), 1.0f));
  btf.missing[btf.entryIndex(0, 2, 3)] = 1;  // view 2, light 3
  Btf zero = btf, mean = btf, nearest = btf;
  EXPECT_FALSE(btf.completed);
  CompletionOptions o;
  o.method = CompletionMethod::Zero;
  completeBtf(zero, o);
  EXPECT_TRUE(zero.completed);  // the header flag the material honours
  EXPECT_EQ(zero.missing, btf.missing);
  EXPECT_EQ(zero.rgb(0, 2, 3), Eigen::Vector3f::Zero());
  o.method = CompletionMethod::Mean;
  completeBtf(mean, o);
  double sv = 0, sl = 0;
  for (size_t v = 0; v < 7; ++v)
    for (size_t l = 0; l < 7; ++l)
      if (!(v == 2 && l == 3)) sv += double(v), sl += double(l);
  EXPECT_NEAR(mean.rgb(0, 2, 3).x(), sv / 48, 1e-2);
  EXPECT_NEAR(mean.rgb(0, 2, 3).y(), sl / 48, 1e-2);
  o.method = CompletionMethod::Nearest;
  completeBtf(nearest, o);
  // The nearest present pair keeps the view or the light and moves the other one ring step.
  Eigen::Vector3f got = nearest.rgb(0, 2, 3);
  EXPECT_TRUE((got.x() == 2.0f) != (got.y() == 3.0f)) << got.transpose();
}

TEST(Completion, ReportsTexelsWithTooFewEntries) {
  Btf truth = subspaceBtf(2, 2, 6, 6, 3, nullptr);
  Btf btf = truth;
  btf.missing.assign(btf.texelCount() * btf.entriesPerTexel(), 0);
  size_t e = btf.entriesPerTexel();
  for (size_t i = 0; i < e; ++i) btf.missing[5 * e + i] = i >= 2;  // texel 5 keeps 2 entries
  CompletionOptions options;
  options.lpca.clusters = 2;
  options.lpca.components = 2;
  CompletionReport r = completeBtf(btf, options);
  ASSERT_EQ(r.tooFewTexels.size(), 1u);
  EXPECT_EQ(r.tooFewTexels[0], 5u);
}

TEST(Completion, UnseenTexelGetsTheMeanOfAllSeenTexelsOrZeros) {
  Btf truth = subspaceBtf(2, 2, 5, 4, 11, nullptr);
  Btf btf = truth;
  size_t e = btf.entriesPerTexel(), d = btf.dimension();
  btf.missing.assign(btf.texelCount() * e, 0);
  for (size_t i = 0; i < e; ++i) btf.missing[7 * e + i] = 1;         // texel 7: never seen
  for (size_t i = 0; i < e; i += 3) btf.missing[2 * e + i] = 1;      // texel 2: a third hidden
  for (const char* method : {"lpca", "nearest", "mean", "zero"}) {
    for (UnseenFill fill : {UnseenFill::Mean, UnseenFill::Zero}) {
      Btf out = btf;
      CompletionOptions options;
      options.method = completionMethodFromName(method);
      options.unseen = fill;
      options.lpca.clusters = 2;
      options.lpca.components = 2;
      options.refitIterations = 1;  // the refit must not train on the unseen texel
      CompletionReport r = completeBtf(out, options);
      ASSERT_EQ(r.unseenTexels, std::vector<size_t>{7}) << method;
      EXPECT_TRUE(r.tooFewTexels.empty()) << method;
      // Brute force: the mean over every other texel of the completed output.
      for (size_t j = 0; j < d; ++j) {
        double sum = 0;
        for (size_t t = 0; t < out.texelCount(); ++t)
          if (t != 7) sum += halfToFloat(out.values[t * d + j]);
        double expected = fill == UnseenFill::Mean ? sum / double(out.texelCount() - 1) : 0.0;
        ASSERT_NEAR(halfToFloat(out.values[7 * d + j]), expected, 1e-3 * std::max(1.0, std::abs(expected)))
            << method << " component " << j;
      }
    }
  }
  EXPECT_EQ(unseenFillFromName("zero"), UnseenFill::Zero);
  EXPECT_THROW(unseenFillFromName("nearest"), dome::InputError);
}

TEST(Completion, NearestFillPicksTheNearestPresentPairByBruteForce) {
  DirectionLayout layout = bonnLayout(3);
  const size_t n = layout.size();
  Btf btf = makeBtf(3, 1, layout, layout);
  for (size_t t = 0; t < 3; ++t)
    for (size_t v = 0; v < n; ++v)
      for (size_t l = 0; l < n; ++l) btf.setRgb(t, v, l, Eigen::Vector3f(float(v), float(l), float(t)));  // the value names its pair
  dome::Rng rng(17);
  btf.missing.assign(btf.texelCount() * btf.entriesPerTexel(), 0);
  const float hideFraction[3] = {0.2f, 0.6f, 0.95f};
  for (size_t t = 0; t < 3; ++t)
    for (size_t e = 0; e < btf.entriesPerTexel(); ++e) btf.missing[t * btf.entriesPerTexel() + e] = rng.uniformFloat() < hideFraction[t];
  for (size_t v = 0; v < n; ++v) btf.missing[btf.entryIndex(2, v, 0)] = 0;  // texel 2 keeps one light column
  Btf filled = btf;
  CompletionOptions o;
  o.method = CompletionMethod::Nearest;
  completeBtf(filled, o);
  auto angle = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); };
  size_t checked = 0;
  for (size_t t = 0; t < 3; ++t)
    for (size_t v = 0; v < n; ++v)
      for (size_t l = 0; l < n; ++l) {
        if (!btf.isMissing(t, v, l)) continue;
        double best = INFINITY;
        for (size_t w = 0; w < n; ++w)
          for (size_t k = 0; k < n; ++k)
            if (!btf.isMissing(t, w, k)) {
              double av = angle(layout.directions[v], layout.directions[w]), al = angle(layout.directions[l], layout.directions[k]);
              best = std::min(best, av * av + al * al);
            }
        Eigen::Vector3f got = filled.rgb(t, v, l);
        size_t w = size_t(std::lround(got.x())), k = size_t(std::lround(got.y()));
        ASSERT_LT(w, n);
        ASSERT_LT(k, n);
        ASSERT_FALSE(btf.isMissing(t, w, k)) << "filled from a missing entry";
        double av = angle(layout.directions[v], layout.directions[w]), al = angle(layout.directions[l], layout.directions[k]);
        ASSERT_NEAR(av * av + al * al, best, 1e-5) << "texel " << t << " view " << v << " light " << l;
        ++checked;
      }
  EXPECT_GT(checked, 500u);  // 19 x 19 pairs per texel, 20%, 60% and 95% hidden
}

TEST(Completion, RidgeFromDataIsExactOnSubspacesAndShrinksOnNoisyData) {
  Btf truth = subspaceBtf(3, 3, 14, 14, 21, nullptr);
  Btf exact = truth;
  hideEntries(exact, HidePattern::Cones, 0.4, 0.5, 9);
  const std::vector<uint8_t> hidden = exact.missing;
  CompletionOptions options;
  options.method = CompletionMethod::Paper;
  options.lpca.clusters = 3;
  options.lpca.components = 3;
  options.ridgeFromData = true;
  completeBtf(exact, options);
  EXPECT_LT(hiddenRmse(truth, exact, hidden), 2e-3);  // the prior is near zero: exact up to half rounding

  // The same texels with noise on every value (the truth stays noise-free):
  // the data prior must complete the hidden entries better than an almost unregularised fit.
  Btf noisy = truth;
  dome::Rng rng(4);
  for (auto& v : noisy.values) v = floatToHalf(halfToFloat(v) + 0.05f * (rng.uniformFloat() - 0.5f) * 3.46f);
  noisy.missing = hidden;
  Btf fixedRidge = noisy, fromData = noisy;
  CompletionOptions fixedOptions = options;
  fixedOptions.ridgeFromData = false;
  fixedOptions.ridge = 1e-7;
  completeBtf(fixedRidge, fixedOptions);
  completeBtf(fromData, options);
  double fixedError = hiddenRmse(truth, fixedRidge, hidden), dataError = hiddenRmse(truth, fromData, hidden);
  EXPECT_LT(dataError, fixedError) << "fixed " << fixedError << " data " << dataError;
}

// hideByMasks hides, in the texels hideEntries would pick, exactly one of the
// given masks per texel (reason bytes kept), and nothing elsewhere; a mask of
// the wrong size, or none, is refused.
TEST(Completion, HideByMasksCopiesAGivenMaskIntoThePickedTexels) {
  SyntheticBtfSpec spec;
  spec.width = 6, spec.height = 5;
  spec.lights = spec.views = bonnLayout(2);
  const Btf truth = syntheticBtf(spec);
  const size_t e = truth.entriesPerTexel();
  std::vector<std::vector<uint8_t>> masks(3, std::vector<uint8_t>(e, 0));
  for (size_t i = 0; i < e; ++i) {
    masks[0][i] = i % 2 ? uint8_t(MissingReason::Occluded) : 0;
    masks[1][i] = i < e / 3 ? uint8_t(MissingReason::Shadowed) : 0;
    masks[2][i] = i % 5 == 0 ? uint8_t(MissingReason::Uncovered) : 0;
  }
  Btf btf = truth, picked = truth;
  hideByMasks(btf, masks, 0.5, 21);
  hideEntries(picked, HidePattern::Random, 1.0, 0.5, 21);  // every entry of the same texels
  std::set<size_t> used;
  size_t chosen = 0;
  for (size_t t = 0; t < btf.texelCount(); ++t) {
    const std::vector<uint8_t> got(btf.missing.begin() + long(t * e), btf.missing.begin() + long((t + 1) * e));
    if (!picked.isMissing(t, 0, 0)) {
      EXPECT_TRUE(std::all_of(got.begin(), got.end(), [](uint8_t x) { return x == 0; })) << t;
      continue;
    }
    ++chosen;
    const auto it = std::find(masks.begin(), masks.end(), got);
    ASSERT_NE(it, masks.end()) << "texel " << t << " holds no given mask";
    used.insert(size_t(it - masks.begin()));
  }
  EXPECT_GT(chosen, 5u);
  EXPECT_GT(used.size(), 1u);
  EXPECT_EQ(btf.values, truth.values);
  Btf other = truth;
  EXPECT_THROW(hideByMasks(other, {}, 0.5, 1), std::invalid_argument);
  EXPECT_THROW(hideByMasks(other, {std::vector<uint8_t>(e + 1, 1)}, 0.5, 1), std::invalid_argument);
}

// Every texel misses a cone of entries: no complete texel at all. The
// paper's method refuses before any work, naming the method that runs; the
// masked methods complete the hidden entries of subspace data.
TEST(Completion, MaskedMethodsNeedNoCompleteTexel) {
  Btf truth = subspaceBtf(3, 3, 12, 12, 5, nullptr);
  Btf btf = truth;
  hideEntries(btf, HidePattern::Cones, 0.4, 1.0, 9);
  const std::vector<uint8_t> complete = completeTexels(btf);
  ASSERT_EQ(std::count(complete.begin(), complete.end(), uint8_t(1)), 0);
  const std::vector<uint8_t> hidden = btf.missing;
  CompletionOptions options;
  options.lpca.clusters = 3;
  options.lpca.components = 3;
  options.ridge = 1e-7;
  Btf paper = btf;
  options.method = CompletionMethod::Paper;
  try {
    completeBtf(paper, options);
    FAIL() << "the paper's method ran without complete texels";
  } catch (const dome::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("masked-lpca"), std::string::npos) << e.what();
  }
  options.method = CompletionMethod::MaskedLpca;
  Btf masked = btf;
  CompletionReport report = completeBtf(masked, options);
  EXPECT_EQ(report.completeTexels, 0u);
  EXPECT_EQ(report.trainingTexels, btf.texelCount());
  EXPECT_LT(hiddenRmse(truth, masked, hidden), 3e-3);
  Btf nearest = btf;
  options.method = CompletionMethod::Nearest;
  completeBtf(nearest, options);
  EXPECT_GT(hiddenRmse(truth, nearest, hidden), 10 * hiddenRmse(truth, masked, hidden));

  // One subspace: the global PCA alone is exact too.
  Btf single = subspaceBtf(1, 4, 10, 10, 8, nullptr), pca = single;
  hideEntries(pca, HidePattern::Random, 0.6, 1.0, 3);
  const std::vector<uint8_t> singleHidden = pca.missing;
  options.method = CompletionMethod::MaskedPca;
  options.lpca.components = 4;
  completeBtf(pca, options);
  EXPECT_LT(hiddenRmse(single, pca, singleHidden), 2e-3);
}

// Fitted on a strided sample of the texels, the model still completes the rest.
TEST(Completion, MaskedModelFromASampleCompletesEveryTexel) {
  Btf truth = subspaceBtf(2, 3, 16, 16, 12, nullptr);
  Btf btf = truth;
  hideEntries(btf, HidePattern::Random, 0.5, 1.0, 4);
  const std::vector<uint8_t> hidden = btf.missing;
  CompletionOptions options;
  options.lpca.clusters = 2;
  options.lpca.components = 3;
  options.ridge = 1e-7;
  options.sampleTexels = 60;
  CompletionReport report = completeBtf(btf, options);
  EXPECT_EQ(report.trainingTexels, 60u);
  EXPECT_LT(hiddenRmse(truth, btf, hidden), 3e-3);
}

// completeBtfFile streams the same completion as completeBtf in memory.
TEST(Completion, FileCompletionEqualsInMemoryCompletion) {
  Btf truth = subspaceBtf(2, 3, 9, 7, 14, nullptr);
  Btf btf = truth;
  hideEntries(btf, HidePattern::Cones, 0.3, 0.8, 5);
  for (size_t i = 0; i < btf.entriesPerTexel(); ++i) btf.missing[4 * btf.entriesPerTexel() + i] = 2;  // texel 4 unseen
  dome::test::TempDir dir;
  writeBtf(dir / "in.btf", btf);
  for (CompletionMethod method : {CompletionMethod::MaskedLpca, CompletionMethod::Paper, CompletionMethod::Nearest}) {
    SCOPED_TRACE(completionMethodName(method));
    CompletionOptions options;
    options.method = method;
    options.lpca.clusters = 2;
    options.lpca.components = 3;
    Btf memory = btf;
    CompletionReport a = completeBtf(memory, options);
    CompletionReport b = completeBtfFile(dir / "in.btf", dir / "out.btf", options);
    Btf file = readBtf(dir / "out.btf");
    EXPECT_TRUE(file.completed);
    EXPECT_EQ(file.values, memory.values);
    EXPECT_EQ(file.missing, btf.missing);
    EXPECT_EQ(a.unseenTexels, b.unseenTexels);
    EXPECT_EQ(a.tooFewTexels, b.tooFewTexels);
  }
  // A budget too small for the sample is refused, naming --memory.
  CompletionOptions tight;
  tight.memoryBytes = 1000;
  try {
    completeBtfFile(dir / "in.btf", dir / "tight.btf", tight);
    FAIL() << "a 1000-byte budget was accepted";
  } catch (const dome::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--memory"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "tight.btf"));
}
