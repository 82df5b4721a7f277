// Kernel normalisation (physics.md 11.8): on a regular lattice, sum_b V_b W_ab = 1 within 1 %
// at the default h/p = 1.3, and the continuous integral is 1 for both kernels.
#include <cmath>

#include <gtest/gtest.h>

#include "solver/core/kernels.hpp"

using namespace lpbf::sph;

namespace {
double lattice_sum(KernelKind k, double h_ratio) {
  const double p = 1.0, h = h_ratio * p;
  double sum = 0.0;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int l = -6; l <= 6; ++l) sum += p * p * p * kernel_W(k, std::sqrt(double(i * i + j * j + l * l)) * p, h);
  return sum;
}
double radial_integral(KernelKind k, bool gradient_moment) {
  // int 4 pi r^2 W dr = 1; -int (4 pi/3) r^3 dW/dr dr = 1 (the moment the Laplacian relies on).
  const double h = 1.0;
  const int n = 200000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * 2.0 * h / n;
    sum += gradient_moment ? -4.0 * M_PI / 3.0 * r * r * r * kernel_dWdr(k, r, h) : 4.0 * M_PI * r * r * kernel_W(k, r, h);
  }
  return sum * 2.0 * h / n;
}
}  // namespace

TEST(Kernels, ContinuousNormalisationIsOne) {
  for (KernelKind k : {KernelKind::wendland_c2, KernelKind::cubic_spline}) {
    EXPECT_NEAR(radial_integral(k, false), 1.0, 1e-9) << kernel_name(k);
    EXPECT_NEAR(radial_integral(k, true), 1.0, 1e-9) << kernel_name(k);
  }
}

TEST(Kernels, LatticeSumWithinOnePercentAtDefaultSmoothing) {
  EXPECT_NEAR(lattice_sum(KernelKind::wendland_c2, 1.3), 1.0, 0.01);
  EXPECT_NEAR(lattice_sum(KernelKind::cubic_spline, 1.3), 1.0, 0.01);
  EXPECT_NEAR(lattice_sum(KernelKind::cubic_spline, 1.2), 1.0, 0.01);
}

TEST(Kernels, CompactSupportAndSignOfGradient) {
  for (KernelKind k : {KernelKind::wendland_c2, KernelKind::cubic_spline}) {
    EXPECT_EQ(kernel_W(k, 2.0, 1.0), 0.0);
    EXPECT_EQ(kernel_dWdr(k, 2.5, 1.0), 0.0);
    for (double r = 0.05; r < 2.0; r += 0.05) EXPECT_LT(kernel_dWdr(k, r, 1.0), 0.0) << r;
  }
  EXPECT_THROW(kernel_from_string("gaussian"), std::runtime_error);
}
