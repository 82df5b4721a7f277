#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "campaign/surrogate/cross_validation.hpp"
#include "campaign/surrogate/low_discrepancy.hpp"
#include "campaign/surrogate/quadratic_surface.hpp"
#include "solver/base/error.hpp"

namespace lpbf::surrogate {
namespace {

double quad3(double p, double v, double s) {  // an arbitrary full quadratic in 3 inputs
  return 2.0 + 0.3 * p - 40.0 * v + 1e3 * s - 1e-3 * p * p + 0.05 * p * v + 3.0 * v * v - 2e4 * s * s + 10 * v * s;
}

TEST(QuadraticSurface, IsExactOnQuadraticData) {
  const UnitBox box = UnitBox::from_bounds(Eigen::Vector3d(50, 0.4, 50e-6), Eigen::Vector3d(200, 1.2, 150e-6));
  const Eigen::MatrixXd X = box.from_unit(sobol_points(15, 3));
  Eigen::VectorXd y(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) y[i] = quad3(X(i, 0), X(i, 1), X(i, 2));
  const QuadraticSurface q = QuadraticSurface::fit(X, y);
  const Eigen::MatrixXd Q = box.from_unit(sobol_points(100, 3, 500));
  const Prediction p = q.predict(Q);
  for (Eigen::Index i = 0; i < Q.rows(); ++i) {
    const double truth = quad3(Q(i, 0), Q(i, 1), Q(i, 2));
    EXPECT_NEAR(p.mean[i], truth, 1e-10 * std::max(1.0, std::abs(truth)));
  }
  EXPECT_LT(q.residual_variance(), 1e-20);
  ModelSpec spec;
  spec.kind = ModelKind::Quadratic;
  const Eigen::MatrixXd Xcv = box.from_unit(sobol_points(40, 3));
  Eigen::VectorXd ycv(Xcv.rows());
  for (Eigen::Index i = 0; i < Xcv.rows(); ++i) ycv[i] = quad3(Xcv(i, 0), Xcv(i, 1), Xcv(i, 2));
  EXPECT_LT(cross_validate(spec, Xcv, ycv, 5).relative_rmse, 1e-9);
}

TEST(QuadraticSurface, VarianceAtReplicatedLevelsIsResidualVarianceOverReplicates) {
  // Three levels, m replicates each: the quadratic passes through the level means, so the
  // variance of the fitted mean at a level is s^2 / m with s^2 the pooled within-level variance.
  constexpr int m = 7;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.3);
  Eigen::MatrixXd X(3 * m, 1);
  Eigen::VectorXd y(3 * m);
  for (int l = 0; l < 3; ++l)
    for (int r = 0; r < m; ++r) {
      X(l * m + r, 0) = 100.0 + 50.0 * l;
      y[l * m + r] = 1.0 + 0.01 * X(l * m + r, 0) + noise(rng);
    }
  const QuadraticSurface q = QuadraticSurface::fit(X, y);
  double pooled = 0;
  for (int l = 0; l < 3; ++l) {
    const double mean = y.segment(l * m, m).mean();
    pooled += (y.segment(l * m, m).array() - mean).square().sum();
    EXPECT_NEAR(q.predict(X.row(l * m)).mean[0], mean, 1e-12);
  }
  pooled /= (3 * m - 3);
  EXPECT_NEAR(q.residual_variance(), pooled, 1e-12);
  for (int l = 0; l < 3; ++l) EXPECT_NEAR(q.predict(X.row(l * m)).variance[0], pooled / m, 1e-12);
}

TEST(QuadraticSurface, RejectsTooFewOrDegeneratePoints) {
  Eigen::MatrixXd X(6, 2);
  X << 0, 0, 1, 0, 0, 1, 1, 1, 0.5, 0.5, 0.2, 0.7;
  EXPECT_THROW(QuadraticSurface::fit(X, Eigen::VectorXd::Ones(6)), Error);  // 6 coefficients need 7 points
  Eigen::MatrixXd line(10, 2);
  for (int i = 0; i < 10; ++i) line.row(i) << i, 2.0 * i;  // all on one line: no curvature information
  try {
    QuadraticSurface::fit(line, Eigen::VectorXd::LinSpaced(10, 0, 1));
    FAIL() << "a collinear design must be rejected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lpbf::surrogate
