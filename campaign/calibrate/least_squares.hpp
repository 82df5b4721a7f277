#pragma once
// Weighted least squares in standardised residuals r_i = (sim_i - measured_i) / sd_i,
// objective chi^2 = sum r_i^2, over parameters mapped affinely onto the unit box, and the
// Gauss-Newton covariance (J^T W J)^-1, W = diag(1/sd^2), at the optimum (J by central finite
// differences, one-sided at a bound) - the usual large-sample approximation, valid when the
// model is nearly linear in the parameters over their uncertainty.
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "campaign/calibrate/optimizer.hpp"

namespace lpbf::calibrate {

struct FitParameter {
  std::string key;  // dotted scene key, e.g. material.absorptivity
  double start = 0, lower = 0, upper = 0;
};

// Simulated value of every observation (columns) at each parameter vector (rows, physical
// units). NaN marks an observation whose case failed. A batch lets the campaign run the
// cases of several parameter vectors (initial designs, finite differences) in parallel.
using Simulator = std::function<Eigen::MatrixXd(const Eigen::MatrixXd& params)>;

// Called once per evaluated parameter vector: params, simulated values, chi^2, and whether
// the values came from a surrogate (true) or from the simulator (false).
using EvaluationLog = std::function<void(const Eigen::VectorXd&, const Eigen::VectorXd&, double, bool)>;

struct LeastSquaresProblem {
  std::vector<FitParameter> parameters;
  Eigen::VectorXd measured, sd;  // per observation

  Eigen::VectorXd to_unit(const Eigen::VectorXd& params) const;
  Eigen::VectorXd from_unit(const Eigen::VectorXd& u) const;
  Eigen::VectorXd start_unit() const;
};

// A failed observation (NaN) counts as a standardised residual of this size: large enough
// that the optimiser leaves the region, finite so that its models stay defined (Dakota's
// "recover" failure policy).
constexpr double kFailedResidual = 1e3;

Eigen::VectorXd standardised_residuals(const Eigen::VectorXd& simulated, const LeastSquaresProblem& p);
double chi_square(const Eigen::VectorXd& simulated, const LeastSquaresProblem& p);

struct Uncertainty {
  bool available = false;
  std::string note;             // why not, or caveats (non-identifiable directions)
  Eigen::MatrixXd jacobian;     // d sim_i / d param_k, physical units
  Eigen::MatrixXd covariance;   // (J^T W J)^-1
  Eigen::VectorXd sd;           // sqrt(diag(covariance))
  Eigen::VectorXd sd_scaled;    // sd * sqrt(chi^2 / (m - n)) when m > n (fit-quality scaled)
  Eigen::MatrixXd correlation;
};

Uncertainty gauss_newton_uncertainty(const Simulator& sim, const LeastSquaresProblem& p, const Eigen::VectorXd& params,
                                     double chi2, double fd_step_unit);

struct FitResult {
  Eigen::VectorXd params;      // physical
  Eigen::VectorXd simulated;   // at params
  Eigen::VectorXd residuals;   // standardised
  double chi2 = 0;
  int evaluations = 0;         // simulator evaluations (parameter vectors), optimisation + Jacobian
  std::string stop;
  Uncertainty uncertainty;
};

// Direct mode: every objective evaluation calls the simulator.
FitResult fit_direct(const Simulator& sim, const LeastSquaresProblem& p, const OptimiserOptions& options,
                     double fd_step_unit, const EvaluationLog& log = {});

}  // namespace lpbf::calibrate
