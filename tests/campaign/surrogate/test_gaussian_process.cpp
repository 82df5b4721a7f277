#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "campaign/surrogate/cross_validation.hpp"
#include "campaign/surrogate/gaussian_process.hpp"
#include "campaign/surrogate/low_discrepancy.hpp"
#include "campaign/surrogate/surrogate.hpp"
#include "solver/base/error.hpp"
#include "tests/campaign/surrogate/test_functions.hpp"

namespace lpbf::surrogate {
namespace {

using testing::branin_rows;

Eigen::MatrixXd branin_design(std::size_t n) {
  const UnitBox box = UnitBox::from_bounds(Eigen::Vector2d(-5, 0), Eigen::Vector2d(10, 15));
  return box.from_unit(sobol_points(n, 2));
}

class GpKernels : public ::testing::TestWithParam<KernelKind> {};

TEST_P(GpKernels, LogLikelihoodGradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::MatrixXd U = sobol_points(25, 2);
  Eigen::VectorXd ys(U.rows());
  for (Eigen::Index i = 0; i < U.rows(); ++i) ys[i] = std::sin(6 * U(i, 0)) + U(i, 1) * U(i, 1) + 0.1 * noise(rng);
  Eigen::VectorXd theta(4);
  theta << std::log(0.4), std::log(0.9), std::log(1.3), std::log(1e-2);
  Eigen::VectorXd g;
  gp_log_marginal_likelihood(GetParam(), U, ys, theta, &g);
  for (Eigen::Index k = 0; k < theta.size(); ++k) {
    const double h = 1e-5;
    Eigen::VectorXd tp = theta, tm = theta;
    tp[k] += h;
    tm[k] -= h;
    const double fd = (gp_log_marginal_likelihood(GetParam(), U, ys, tp, nullptr) -
                       gp_log_marginal_likelihood(GetParam(), U, ys, tm, nullptr)) / (2 * h);
    EXPECT_NEAR(g[k], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "component " << k;
  }
}

TEST_P(GpKernels, InterpolatesNoiseFreeDataWithVanishingVariance) {
  // A deterministic response: the noise is fixed at the floor, as for a deterministic solver.
  const Eigen::MatrixXd X = branin_design(30);
  const Eigen::VectorXd y = branin_rows(X);
  GpOptions opt;
  opt.kernel = GetParam();
  opt.fixed_noise_variance = 1e-10;
  const GaussianProcess gp = GaussianProcess::fit(X, y, opt);
  const Prediction p = gp.predict(X);
  const double range = y.maxCoeff() - y.minCoeff();
  EXPECT_LT((p.mean - y).cwiseAbs().maxCoeff(), 1e-4 * range);
  EXPECT_LT(p.variance.maxCoeff(), 1e-8 * range * range);
}

TEST(GaussianProcess, EstimatedNoiseOfExactDataSinksToTheFloor) {
  // Matern 5/2 matches Branin's smoothness; the likelihood then has no use for noise.
  const Eigen::MatrixXd X = branin_design(30);
  const Eigen::VectorXd y = branin_rows(X);
  const GaussianProcess gp = GaussianProcess::fit(X, y, GpOptions{});
  EXPECT_LT(std::exp(gp.hyper().log_noise_variance), 1e-8);
  EXPECT_LT((gp.predict(X).mean - y).cwiseAbs().maxCoeff(), 1e-4 * (y.maxCoeff() - y.minCoeff()));
}

TEST_P(GpKernels, RecoversBraninWithinThreePermilleOfItsRange) {
  // 60 Sobol' points; error checked on 2000 other points of the domain.
  const Eigen::MatrixXd X = branin_design(60);
  const Eigen::VectorXd y = branin_rows(X);
  GpOptions opt;
  opt.kernel = GetParam();
  const GaussianProcess gp = GaussianProcess::fit(X, y, opt);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd Q(2000, 2);
  for (Eigen::Index i = 0; i < Q.rows(); ++i) Q.row(i) << -5 + 15 * u(rng), 15 * u(rng);
  const Eigen::VectorXd truth = branin_rows(Q);
  const Prediction p = gp.predict(Q);
  const double range = truth.maxCoeff() - truth.minCoeff();
  const double rmse = std::sqrt((p.mean - truth).squaredNorm() / static_cast<double>(Q.rows()));
  RecordProperty("branin_rmse_over_range", std::to_string(rmse / range));
  EXPECT_LT(rmse, 0.003 * range);
  // The predicted sd must be of the size of the actual error, not orders off.
  const double mean_sd = p.variance.cwiseSqrt().mean();
  EXPECT_GT(mean_sd, 0.1 * rmse);
  EXPECT_LT(mean_sd, 10 * rmse);
}

TEST_P(GpKernels, CrossValidationErrorOfSmoothFunctionIsSmall) {
  const Eigen::MatrixXd X = branin_design(60);
  const Eigen::VectorXd y = branin_rows(X);
  ModelSpec spec;
  spec.gp.kernel = GetParam();
  spec.gp.restarts = 3;
  const CrossValidation cv = cross_validate(spec, X, y, 5);
  RecordProperty("branin_cv_relative_rmse", std::to_string(cv.relative_rmse));
  EXPECT_EQ(cv.folds, 5);
  EXPECT_LT(cv.relative_rmse, 0.02);
  EXPECT_GT(cv.rmse, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Kernels, GpKernels,
                         ::testing::Values(KernelKind::SquaredExponential, KernelKind::Matern52),
                         [](const auto& info) { return kernel_name(info.param); });

TEST(GaussianProcess, RecoversOneDimensionalFunction) {
  Eigen::MatrixXd X(12, 1);
  for (int i = 0; i < 12; ++i) X(i, 0) = i / 11.0;
  const auto f = [](double x) { return std::sin(2 * std::numbers::pi * x) + 0.5 * x; };
  Eigen::VectorXd y(12);
  for (int i = 0; i < 12; ++i) y[i] = f(X(i, 0));
  const GaussianProcess gp = GaussianProcess::fit(X, y, GpOptions{});
  Eigen::MatrixXd Q(201, 1);
  for (int i = 0; i < 201; ++i) Q(i, 0) = i / 200.0;
  const Prediction p = gp.predict(Q);
  double worst = 0;
  for (int i = 0; i < 201; ++i) worst = std::max(worst, std::abs(p.mean[i] - f(Q(i, 0))));
  EXPECT_LT(worst, 5e-3);  // 0.25 % of the function's range (2)
}

TEST(GaussianProcess, VarianceGrowsAwayFromTheData) {
  Eigen::MatrixXd X(6, 1);
  X << 0.0, 0.2, 0.4, 0.6, 0.8, 1.0;
  Eigen::VectorXd y = (3.0 * X.col(0).array()).sin();
  const GaussianProcess gp = GaussianProcess::fit(X, y, GpOptions{});
  Eigen::MatrixXd Q(6, 1);
  Q << 0.4, 0.5, 1.1, 1.3, 2.0, 1e3;  // on a point, between points, then further and further out
  const Prediction p = gp.predict(Q);
  EXPECT_LT(p.variance[0], 1e-8);
  for (int i = 1; i < 5; ++i) EXPECT_LT(p.variance[i], p.variance[i + 1]) << "at " << Q(i + 1, 0);
  EXPECT_GT(p.variance[1], 10 * p.variance[0]);
  // Far away the GP reverts to its prior: the mean to the data mean, the variance to s2.
  const double prior = std::exp(gp.hyper().log_signal_variance) * gp.y_sd() * gp.y_sd();
  EXPECT_NEAR(p.variance[5], prior, 1e-6 * prior);
  EXPECT_NEAR(p.mean[5], y.mean(), 1e-6);
}

TEST(GaussianProcess, DuplicatePointsStayFiniteThanksToJitter) {
  Eigen::MatrixXd X = branin_design(12);
  Eigen::MatrixXd Xd(24, 2);
  Xd << X, X;  // every point twice
  const Eigen::VectorXd y = branin_rows(Xd);
  GpOptions opt;
  opt.kernel = KernelKind::SquaredExponential;
  opt.fixed_noise_variance = 1e-18;  // no noise to hide the singularity behind
  const GaussianProcess gp = GaussianProcess::fit(Xd, y, opt);
  EXPECT_GT(gp.jitter(), 0.0);
  EXPECT_TRUE(std::isfinite(gp.log_marginal_likelihood()));
  const Prediction p = gp.predict(branin_design(50));
  EXPECT_TRUE(p.mean.allFinite());
  EXPECT_TRUE(p.variance.allFinite());
  EXPECT_LT((gp.predict(X).mean - branin_rows(X)).cwiseAbs().maxCoeff(), 1e-3 * (y.maxCoeff() - y.minCoeff()));
}

TEST(GaussianProcess, EstimatesNoiseOfNoisyData) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  Eigen::MatrixXd X(80, 1);
  Eigen::VectorXd y(80);
  for (int i = 0; i < 80; ++i) {
    X(i, 0) = i / 79.0;
    y[i] = std::sin(4 * X(i, 0)) + noise(rng);
  }
  const GaussianProcess gp = GaussianProcess::fit(X, y, GpOptions{});
  const double noise_sd = std::sqrt(std::exp(gp.hyper().log_noise_variance)) * gp.y_sd();
  EXPECT_NEAR(noise_sd, 0.05, 0.015);  // 80 residuals: the sd of an sd estimate is ~8 %
}

TEST(GaussianProcess, RejectsBadTrainingData) {
  Eigen::MatrixXd X(3, 1);
  X << 0, 1, 2;
  Eigen::VectorXd y(3);
  y << 1, std::nan(""), 2;
  EXPECT_THROW(GaussianProcess::fit(X, y, GpOptions{}), Error);
  EXPECT_THROW(GaussianProcess::fit(X, Eigen::VectorXd::Ones(2), GpOptions{}), Error);
}

}  // namespace
}  // namespace lpbf::surrogate
