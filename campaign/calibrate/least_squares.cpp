#include "campaign/calibrate/least_squares.hpp"

#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::calibrate {

Eigen::VectorXd LeastSquaresProblem::to_unit(const Eigen::VectorXd& x) const {
  Eigen::VectorXd u(x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    const auto& q = parameters[static_cast<std::size_t>(k)];
    u[k] = (x[k] - q.lower) / (q.upper - q.lower);
  }
  return u;
}

Eigen::VectorXd LeastSquaresProblem::from_unit(const Eigen::VectorXd& u) const {
  Eigen::VectorXd x(u.size());
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    const auto& q = parameters[static_cast<std::size_t>(k)];
    x[k] = q.lower + u[k] * (q.upper - q.lower);
  }
  return x;
}

Eigen::VectorXd LeastSquaresProblem::start_unit() const {
  Eigen::VectorXd x(static_cast<Eigen::Index>(parameters.size()));
  for (std::size_t k = 0; k < parameters.size(); ++k) x[static_cast<Eigen::Index>(k)] = parameters[k].start;
  return to_unit(x);
}

Eigen::VectorXd standardised_residuals(const Eigen::VectorXd& simulated, const LeastSquaresProblem& p) {
  if (simulated.size() != p.measured.size())
    throw Error(fmt::format("calibration: {} simulated values for {} observations", simulated.size(), p.measured.size()));
  Eigen::VectorXd r(simulated.size());
  for (Eigen::Index i = 0; i < r.size(); ++i)
    r[i] = std::isfinite(simulated[i]) ? (simulated[i] - p.measured[i]) / p.sd[i] : kFailedResidual;
  return r;
}

double chi_square(const Eigen::VectorXd& simulated, const LeastSquaresProblem& p) {
  return standardised_residuals(simulated, p).squaredNorm();
}

Uncertainty gauss_newton_uncertainty(const Simulator& sim, const LeastSquaresProblem& p, const Eigen::VectorXd& params,
                                     double chi2, double h) {
  const Eigen::Index n = params.size(), m = p.measured.size();
  const Eigen::VectorXd u = p.to_unit(params);
  // All 2n displaced points in one batch: the campaign runs them in parallel.
  Eigen::MatrixXd X(2 * n, n);
  Eigen::VectorXd du(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::VectorXd up = u, dn = u;
    up[k] = std::min(1.0, u[k] + h);
    dn[k] = std::max(0.0, u[k] - h);
    du[k] = up[k] - dn[k];
    X.row(2 * k) = p.from_unit(up).transpose();
    X.row(2 * k + 1) = p.from_unit(dn).transpose();
  }
  const Eigen::MatrixXd S = sim(X);
  Uncertainty out;
  out.jacobian.resize(m, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto& q = p.parameters[static_cast<std::size_t>(k)];
    out.jacobian.col(k) = (S.row(2 * k) - S.row(2 * k + 1)).transpose() / (du[k] * (q.upper - q.lower));
  }
  if (!out.jacobian.allFinite()) {
    out.note = "a finite-difference case failed: no Gauss-Newton covariance";
    return out;
  }
  const Eigen::MatrixXd Jw = p.sd.cwiseInverse().asDiagonal() * out.jacobian;
  const Eigen::MatrixXd A = Jw.transpose() * Jw;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  const double top = eig.eigenvalues().maxCoeff();
  if (!(top > 0) || eig.eigenvalues().minCoeff() <= 1e-12 * top) {
    out.note = "J^T W J is singular: the data do not determine every parameter (a parameter has no effect on the "
               "targets, or two parameters trade off exactly)";
    return out;
  }
  out.covariance = eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  out.sd = out.covariance.diagonal().cwiseSqrt();
  out.correlation = out.sd.cwiseInverse().asDiagonal() * out.covariance * out.sd.cwiseInverse().asDiagonal();
  out.sd_scaled = m > n ? Eigen::VectorXd(out.sd * std::sqrt(chi2 / static_cast<double>(m - n))) : out.sd;
  out.available = true;
  if (m <= n) out.note = "no more observations than parameters: sd_scaled equals sd";
  return out;
}

FitResult fit_direct(const Simulator& sim, const LeastSquaresProblem& p, const OptimiserOptions& options, double fd_step,
                     const EvaluationLog& log) {
  const auto n = static_cast<Eigen::Index>(p.parameters.size());
  if (n == 0) throw Error("calibration: no parameters to fit");
  int evaluations = 0;
  FitResult fit;
  double best = std::numeric_limits<double>::infinity();
  const UnitObjective objective = [&](const Eigen::VectorXd& u) {
    const Eigen::VectorXd x = p.from_unit(u);
    const Eigen::VectorXd s = sim(x.transpose()).row(0).transpose();
    ++evaluations;
    const double chi2 = chi_square(s, p);
    if (log) log(x, s, chi2, false);
    if (chi2 < best) {
      best = chi2;
      fit.params = x;
      fit.simulated = s;
    }
    return chi2;
  };
  const OptimiserResult r = minimise_in_unit_box(objective, p.start_unit(), options);
  fit.residuals = standardised_residuals(fit.simulated, p);
  fit.chi2 = fit.residuals.squaredNorm();
  fit.stop = r.stop;
  fit.uncertainty = gauss_newton_uncertainty(sim, p, fit.params, fit.chi2, fd_step);
  fit.evaluations = evaluations + 2 * static_cast<int>(n);
  return fit;
}

}  // namespace lpbf::calibrate
