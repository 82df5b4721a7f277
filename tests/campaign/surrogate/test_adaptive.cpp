#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "campaign/surrogate/adaptive.hpp"

namespace lpbf::surrogate {
namespace {

// Monte-Carlo reference for EI: E[max(0, loss(best) - loss(Y))].
double mc_ei(double mu, double sd, Goal goal, double best, double target) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> n(mu, sd);
  double sum = 0;
  const int N = 400000;
  for (int i = 0; i < N; ++i) {
    const double y = n(rng);
    const double gain = goal == Goal::Minimise ? best - y : goal == Goal::Maximise ? y - best : best - std::abs(y - target);
    sum += std::max(0.0, gain);
  }
  return sum / N;
}

TEST(ExpectedImprovement, ClosedFormsMatchMonteCarlo) {
  struct Case {
    Goal goal;
    double mu, sd, best, target;
  };
  for (const Case c : {Case{Goal::Minimise, 1.0, 0.5, 0.8, 0}, Case{Goal::Maximise, 1.0, 0.5, 1.4, 0},
                       Case{Goal::Target, 2.0, 0.7, 0.3, 2.5}, Case{Goal::Target, 2.5, 0.1, 0.3, 2.5},
                       Case{Goal::Target, 0.0, 1.0, 0.2, 3.0}}) {
    const Eigen::VectorXd ei =
        expected_improvement(Eigen::VectorXd::Constant(1, c.mu), Eigen::VectorXd::Constant(1, c.sd), c.goal, c.best, c.target);
    EXPECT_NEAR(ei[0], mc_ei(c.mu, c.sd, c.goal, c.best, c.target), 3e-3 * c.sd + 1e-6)
        << "goal " << static_cast<int>(c.goal) << " mu " << c.mu;
  }
}

GaussianProcess gp_on(const Eigen::VectorXd& xs, double (*f)(double)) {
  Eigen::MatrixXd X(xs.size(), 1);
  X.col(0) = xs;
  Eigen::VectorXd y(xs.size());
  for (Eigen::Index i = 0; i < xs.size(); ++i) y[i] = f(xs[i]);
  return GaussianProcess::fit(X, y, GpOptions{});
}

TEST(AdaptiveSampling, MaxVarianceGoesWhereThereIsNoData) {
  Eigen::VectorXd xs(6);
  xs << 0.0, 0.1, 0.2, 0.3, 0.4, 0.5;  // nothing in (0.5, 1]
  const GaussianProcess gp = gp_on(xs, [](double x) { return std::sin(5 * x); });
  const UnitBox bounds = UnitBox::from_bounds(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1));
  AcquisitionSpec spec;
  const Eigen::MatrixXd P = propose_points(gp, bounds, 3, spec);
  ASSERT_EQ(P.rows(), 3);
  EXPECT_NEAR(P(0, 0), 1.0, 1e-3);  // the far corner is the most uncertain point
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(P(i, 0), 0.5);
    EXPECT_LE(P(i, 0), 1.0);
    for (int j = 0; j < i; ++j) EXPECT_GT(std::abs(P(i, 0) - P(j, 0)), 0.05) << "batch points must spread";
  }
}

TEST(AdaptiveSampling, ExpectedImprovementFindsTheMinimumAndTheTarget) {
  Eigen::VectorXd xs(6);
  xs << 0.0, 0.2, 0.4, 0.6, 0.8, 1.0;
  const auto f = [](double x) { return (x - 0.7) * (x - 0.7); };
  const GaussianProcess gp = gp_on(xs, f);
  const UnitBox bounds = UnitBox::from_bounds(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1));
  AcquisitionSpec spec;
  spec.kind = Acquisition::ExpectedImprovement;
  spec.goal = Goal::Minimise;
  EXPECT_NEAR(propose_points(gp, bounds, 1, spec)(0, 0), 0.7, 0.05);
  // The target 0.04 is crossed at x = 0.5 and x = 0.9, neither observed: one proposal goes
  // to a crossing, and a batch of two covers both, whichever lie conditions the batch.
  spec.goal = Goal::Target;
  spec.target = 0.04;
  const double x = propose_points(gp, bounds, 1, spec)(0, 0);
  EXPECT_TRUE(std::abs(x - 0.5) < 0.03 || std::abs(x - 0.9) < 0.03) << x;
  for (const BatchLie lie : {BatchLie::KrigingBeliever, BatchLie::ConstantLiar}) {
    spec.lie = lie;
    const Eigen::MatrixXd B = propose_points(gp, bounds, 2, spec);
    const double lo = std::min(B(0, 0), B(1, 0)), hi = std::max(B(0, 0), B(1, 0));
    EXPECT_NEAR(lo, 0.5, 0.03) << "lie " << static_cast<int>(lie);
    EXPECT_NEAR(hi, 0.9, 0.03) << "lie " << static_cast<int>(lie);
  }
}

}  // namespace
}  // namespace lpbf::surrogate
