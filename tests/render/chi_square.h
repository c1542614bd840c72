// Pearson chi-square test of a direction sampler against its density, after
// Mitsuba 3's framework: a theta-phi histogram of samples, expected counts
// from integrating the pdf over each cell (Gauss-Legendre), cells with expected
// counts below 5 pooled, and the p-value compared with a Sidak-corrected
// significance level. Shared by the render (and later btf) tests.
#pragma once
#include "dome/render/frame.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dome::render::test {

// Every chi-square test of the suite shares alpha = 0.01 through Sidak's
// correction over this many tests.
constexpr int kChiSquareTestCount = 22;

struct ChiSquareResult {
  double statistic = 0, pValue = 1;
  int dof = 0;
  bool passed = false;
  std::string message;  // what failed (for the assertion)
};

// Regularised upper incomplete gamma Q(a, x): the chi-square survival
// function is Q(dof / 2, chi2 / 2).
double regularizedGammaQ(double a, double x);

struct ChiSquareTest {
  int thetaBins = 20, phiBins = 40;
  int sampleCount = 200000;
  int integrationSteps = 24;  // Gauss-Legendre sub-intervals per cell and axis (kinks in pdfs need many)
  double alpha = 0.01;
  // Draw one direction from uniform numbers (nothing when the sample is lost).
  std::function<std::optional<Vec3>(const Vec2& u2, float uc)> sample;
  std::function<double(const Vec3& direction)> pdf;  // solid-angle density

  ChiSquareResult run(uint64_t seed) const;
};

// The statistic from observed and expected counts (pooling included).
ChiSquareResult chiSquareFromCounts(const std::vector<double>& observed, const std::vector<double>& expected,
                                    double sampleCount, double alpha, int testCount);

}  // namespace dome::render::test
