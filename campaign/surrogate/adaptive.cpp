#include "campaign/surrogate/adaptive.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include <fmt/core.h>
#include <nlopt.hpp>

#include "campaign/surrogate/low_discrepancy.hpp"
#include "solver/base/error.hpp"

namespace lpbf::surrogate {

namespace {

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }
double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi); }

double goal_loss(double y, Goal goal, double target) {
  switch (goal) {
    case Goal::Minimise: return y;
    case Goal::Maximise: return -y;
    case Goal::Target: return std::abs(y - target);
  }
  return y;
}

// E[(g* - |Y - t|)+] for Y ~ N(mu, s^2): the integral of (y - a) over [a, t] and of (b - y)
// over [t, b], a = t - g*, b = t + g*, using int_l^u y p(y) dy = mu dPhi - s dphi.
double target_ei(double mu, double s, double gbest, double t) {
  const double a = t - gbest, b = t + gbest;
  const double za = (a - mu) / s, zt = (t - mu) / s, zb = (b - mu) / s;
  const double lower = (mu - a) * (normal_cdf(zt) - normal_cdf(za)) - s * (normal_pdf(zt) - normal_pdf(za));
  const double upper = (b - mu) * (normal_cdf(zb) - normal_cdf(zt)) + s * (normal_pdf(zb) - normal_pdf(zt));
  return std::max(0.0, lower + upper);
}

enum class Score { ExpectedImprovement, Variance, Feasibility };

struct Search {
  const GaussianProcess* gp;
  const UnitBox* bounds;
  const AcquisitionSpec* spec;
  Score mode;
  double best;

  Eigen::VectorXd score(const Eigen::MatrixXd& U) const {
    const Prediction p = gp->predict(bounds->from_unit(U));
    if (mode == Score::Variance) return p.variance;
    const Eigen::VectorXd sd = p.variance.cwiseSqrt();
    if (mode == Score::ExpectedImprovement) return expected_improvement(p.mean, sd, spec->goal, best, spec->target);
    // Expected feasibility E[(eps - |Y - t|)+], eps = 2 sd (Bichon et al. 2008, AIAA J. 46,
    // 2459): the target-EI integral with the best distance replaced by 2 sd, independent of
    // the best observed point, so it keeps tracing the contour once a point has hit it.
    Eigen::VectorXd f(sd.size());
    for (Eigen::Index i = 0; i < sd.size(); ++i)
      f[i] = sd[i] > 1e-300 ? target_ei(p.mean[i], sd[i], 2 * sd[i], spec->target) : 0.0;
    return f;
  }
};

double negative_score(const std::vector<double>& u, std::vector<double>&, void* data) {
  const auto* s = static_cast<const Search*>(data);
  Eigen::MatrixXd U(1, static_cast<Eigen::Index>(u.size()));
  for (std::size_t i = 0; i < u.size(); ++i) U(0, static_cast<Eigen::Index>(i)) = std::clamp(u[i], 0.0, 1.0);
  return -s->score(U)[0];
}

Eigen::VectorXd maximise(const Search& s, const Eigen::MatrixXd& candidates, double& best_value) {
  const Eigen::VectorXd sc = s.score(candidates);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(sc.size()));
  std::iota(order.begin(), order.end(), 0);
  const std::size_t keep = std::min<std::size_t>(std::max<std::size_t>(s.spec->polish, 1), order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                    [&](Eigen::Index a, Eigen::Index b) { return sc[a] > sc[b]; });
  Eigen::VectorXd best = candidates.row(order[0]).transpose();
  best_value = sc[order[0]];
  const auto d = static_cast<unsigned>(candidates.cols());
  for (std::size_t k = 0; k < keep; ++k) {
    std::vector<double> u(d);
    for (unsigned i = 0; i < d; ++i) u[i] = candidates(order[k], i);
    nlopt::opt o(nlopt::LN_BOBYQA, d);
    o.set_lower_bounds(0.0);
    o.set_upper_bounds(1.0);
    o.set_min_objective(negative_score, const_cast<Search*>(&s));
    o.set_initial_step(0.02);
    o.set_maxeval(150);
    o.set_xtol_abs(1e-5);
    double f = 0;
    try {
      o.optimize(u, f);
    } catch (const std::exception&) {
      // a failed polish keeps the candidate it started from
      continue;
    }
    if (-f > best_value) {
      best_value = -f;
      for (unsigned i = 0; i < d; ++i) best[i] = std::clamp(u[i], 0.0, 1.0);
    }
  }
  return best;
}

}  // namespace

double best_observed(const Eigen::VectorXd& y, Goal goal, double target) {
  if (y.size() == 0) throw Error("adaptive sampling: no observations");
  double best = goal_loss(y[0], goal, target);
  for (Eigen::Index i = 1; i < y.size(); ++i) best = std::min(best, goal_loss(y[i], goal, target));
  // Report in response units for min/max, as a distance for target.
  return goal == Goal::Maximise ? -best : best;
}

Eigen::VectorXd expected_improvement(const Eigen::VectorXd& mean, const Eigen::VectorXd& sd, Goal goal, double best,
                                     double target) {
  Eigen::VectorXd ei(mean.size());
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    const double mu = mean[i], s = sd[i];
    if (!(s > 1e-300)) {
      ei[i] = std::max(0.0, goal == Goal::Minimise   ? best - mu
                            : goal == Goal::Maximise ? mu - best
                                                     : best - std::abs(mu - target));
      continue;
    }
    if (goal == Goal::Target) {
      ei[i] = target_ei(mu, s, best, target);
      continue;
    }
    const double gain = goal == Goal::Minimise ? best - mu : mu - best;
    const double z = gain / s;
    ei[i] = std::max(0.0, gain * normal_cdf(z) + s * normal_pdf(z));
  }
  return ei;
}

Eigen::MatrixXd propose_points(const GaussianProcess& gp_in, const UnitBox& bounds, std::size_t n,
                               const AcquisitionSpec& spec) {
  if (bounds.dims() != gp_in.box().dims())
    throw Error(fmt::format("adaptive sampling: bounds have {} inputs, the model {}", bounds.dims(), gp_in.box().dims()));
  const auto d = static_cast<std::size_t>(bounds.dims());
  const std::size_t nc = spec.candidates ? spec.candidates : std::max<std::size_t>(2048, 512 * d);
  const Eigen::MatrixXd candidates = sobol_points(nc, d);
  Eigen::MatrixXd out(static_cast<Eigen::Index>(n), bounds.dims());
  GaussianProcess gp = gp_in;
  for (std::size_t k = 0; k < n; ++k) {
    Search s{&gp, &bounds, &spec, spec.kind == Acquisition::MaxVariance ? Score::Variance : Score::ExpectedImprovement,
             best_observed(gp.training_y(), spec.goal, spec.target)};
    double value = 0;
    Eigen::VectorXd u = maximise(s, candidates, value);
    // Negligible EI (below 1e-9 of the response sd, e.g. once believed points already hit
    // the target): maximising it further would only pick near-duplicates.
    if (s.mode == Score::ExpectedImprovement && !(value > 1e-9 * gp.y_sd())) {
      s.mode = spec.goal == Goal::Target ? Score::Feasibility : Score::Variance;
      u = maximise(s, candidates, value);
      if (!(value > 1e-9 * gp.y_sd())) {
        s.mode = Score::Variance;
        u = maximise(s, candidates, value);
      }
    }
    const Eigen::VectorXd x = bounds.point_from_unit(u);
    out.row(static_cast<Eigen::Index>(k)) = x.transpose();
    if (k + 1 == n) break;
    const double mu = gp.predict(x.transpose()).mean[0];
    double lie = mu;
    if (spec.lie == BatchLie::ConstantLiar) {
      // The optimistic constant lie: as good as the best so far (CL-min / CL-max); for a
      // target, that it was hit exactly.
      const Eigen::VectorXd& y = gp.training_y();
      lie = spec.goal == Goal::Minimise ? y.minCoeff() : spec.goal == Goal::Maximise ? y.maxCoeff() : spec.target;
    }
    gp = gp.with_point(x, lie);
  }
  return out;
}

}  // namespace lpbf::surrogate
