#include "chi_square.h"

#include "dome/datasets/random.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace dome::render::test {

double regularizedGammaQ(double a, double x) {
  if (x <= 0) return 1.0;
  double lnPrefix = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1) {
    // Series for P, then Q = 1 - P.
    double sum = 1 / a, term = sum;
    for (int n = 1; n < 100000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return std::max(0.0, 1 - sum * std::exp(lnPrefix));
  }
  // Continued fraction for Q (modified Lentz).
  double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1 / d;
    double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-15) break;
  }
  return std::exp(lnPrefix) * h;
}

ChiSquareResult chiSquareFromCounts(const std::vector<double>& observed, const std::vector<double>& expected,
                                    double sampleCount, double alpha, int testCount) {
  ChiSquareResult r;
  std::vector<size_t> order(expected.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
  double pooledObs = 0, pooledExp = 0;
  int cells = 0;
  for (size_t i : order) {
    if (expected[i] == 0) {
      if (observed[i] > 0) {
        std::ostringstream m;
        m << "cell " << i << " has " << observed[i] << " samples where the pdf is zero";
        r.message = m.str();
        return r;
      }
      continue;
    }
    if (expected[i] < 5) {
      pooledObs += observed[i], pooledExp += expected[i];
      continue;
    }
    double diff = observed[i] - expected[i];
    r.statistic += diff * diff / expected[i];
    ++cells;
  }
  if (pooledExp > 0) {
    double diff = pooledObs - pooledExp;
    r.statistic += diff * diff / pooledExp;
    ++cells;
  }
  double totalObs = std::accumulate(observed.begin(), observed.end(), 0.0);
  double totalExp = std::accumulate(expected.begin(), expected.end(), 0.0);
  r.dof = std::max(1, cells - 1);
  r.pValue = regularizedGammaQ(0.5 * r.dof, 0.5 * r.statistic);
  double sidak = 1 - std::pow(1 - alpha, 1.0 / testCount);
  r.passed = r.pValue >= sidak;
  std::ostringstream m;
  m << "chi2 " << r.statistic << " dof " << r.dof << " p " << r.pValue << " (threshold " << sidak << "), observed "
    << totalObs << " expected " << totalExp << " of " << sampleCount;
  r.message = m.str();
  return r;
}

ChiSquareResult ChiSquareTest::run(uint64_t seed) const {
  const double pi = 3.14159265358979323846;
  std::vector<double> observed(size_t(thetaBins) * phiBins, 0.0), expected(observed.size(), 0.0);
  Rng rng(seed, 7);
  for (int i = 0; i < sampleCount; ++i) {
    Vec2 u(rng.uniformFloat(), rng.uniformFloat());
    float uc = rng.uniformFloat();
    auto d = sample(u, uc);
    if (!d) continue;
    Vec3 w = d->normalized();
    double theta = std::acos(std::clamp(double(w.z()), -1.0, 1.0));
    double phi = std::atan2(double(w.y()), double(w.x()));
    if (phi < 0) phi += 2 * pi;
    int ti = std::clamp(int(theta / pi * thetaBins), 0, thetaBins - 1);
    int pj = std::clamp(int(phi / (2 * pi) * phiBins), 0, phiBins - 1);
    observed[size_t(ti) * phiBins + pj] += 1;
  }
  // Expected counts: N * integral of pdf sin(theta) over each cell, by
  // composite two-point Gauss-Legendre (order 4, and it never evaluates on a
  // cell edge, where piecewise-constant densities such as env maps jump).
  const int n = integrationSteps;
  const double g = 0.5 / std::sqrt(3.0);
  for (int ti = 0; ti < thetaBins; ++ti)
    for (int pj = 0; pj < phiBins; ++pj) {
      double t0 = pi * ti / thetaBins, t1 = pi * (ti + 1) / thetaBins;
      double p0 = 2 * pi * pj / phiBins, p1 = 2 * pi * (pj + 1) / phiBins;
      double ht = (t1 - t0) / n, hp = (p1 - p0) / n, sum = 0;
      for (int a = 0; a < 2 * n; ++a) {
        double theta = t0 + ht * (a / 2 + 0.5 + (a % 2 ? g : -g));
        for (int b = 0; b < 2 * n; ++b) {
          double phi = p0 + hp * (b / 2 + 0.5 + (b % 2 ? g : -g));
          Vec3 w(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)));
          sum += pdf(w) * std::sin(theta);
        }
      }
      expected[size_t(ti) * phiBins + pj] = sum * ht * hp / 4 * sampleCount;
    }
  return chiSquareFromCounts(observed, expected, sampleCount, alpha, kChiSquareTestCount);
}

}  // namespace dome::render::test
