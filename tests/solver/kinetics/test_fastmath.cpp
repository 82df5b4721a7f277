// The vectorisable exp / log / log1p of the batch kernels against libm, in ulp.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "solver/kinetics/fastmath.hpp"

namespace fm = lpbf::kinetics::fastmath;

namespace {
double ulps(double got, double want) {
  if (got == want) return 0;
  return std::abs(got - want) / std::abs(std::nextafter(want, 2 * want + 1) - want);
}
}  // namespace

TEST(FastMath, ExpWithinFourUlp) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> x(-700, 700), small(-1e-3, 1e-3);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double a = i % 2 ? x(rng) : small(rng);
    worst = std::max(worst, ulps(fm::exp(a), std::exp(a)));
  }
  EXPECT_LE(worst, 4.0);
  EXPECT_EQ(fm::exp(0.0), 1.0);
  EXPECT_NEAR(fm::exp(-800.0), 0.0, 1e-300);
}

TEST(FastMath, LogAndLog1pWithinFourUlp) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> e(-300, 300), y(-0.999, 10);
  double worst_log = 0, worst_log1p = 0;
  for (int i = 0; i < 200000; ++i) {
    const double a = std::pow(10.0, e(rng));
    worst_log = std::max(worst_log, ulps(fm::log(a), std::log(a)));
    const double b = i % 3 == 0 ? y(rng) : (i % 3 == 1 ? std::pow(10.0, -e(rng) / 20 - 3) : -std::pow(10.0, -e(rng) / 20 - 3));
    worst_log1p = std::max(worst_log1p, ulps(fm::log1p(b), std::log1p(b)));
  }
  EXPECT_LE(worst_log, 4.0);
  EXPECT_LE(worst_log1p, 4.0);
  EXPECT_EQ(fm::log(1.0), 0.0);
  EXPECT_EQ(fm::log1p(1e-300), 1e-300);
}
