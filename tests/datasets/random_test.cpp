#include "dome/datasets/random.h"

#include <gtest/gtest.h>
#include <cmath>
#include <vector>

using namespace dome;

TEST(Random, SameSeedSameSequenceDifferentStreamsDiffer) {
  Rng a(42, 1), b(42, 1), c(42, 2);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    uint32_t x = a.nextU32();
    EXPECT_EQ(x, b.nextU32());
    differs |= x != c.nextU32();
  }
  EXPECT_TRUE(differs);
}

TEST(Random, UniformMomentsAndRange) {
  Rng rng(9);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    double u = rng.uniformFloat();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  double mean = sum / n, variance = sum2 / n - mean * mean;
  // Standard error of the mean is sqrt(1/12/n) ~ 6.5e-4: allow 5 sigma.
  EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(variance, 1.0 / 12, 0.002);
}

TEST(Random, UniformIntCoversRangeEvenly) {
  Rng rng(5);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) counts[rng.uniformInt(7)]++;
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}
