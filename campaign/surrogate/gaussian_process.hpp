#pragma once
// Gaussian-process regression (Rasmussen & Williams 2006, Alg. 2.1) on unit-box inputs and
// standardised outputs, zero prior mean on the standardised scale.
// Hyper-parameters (ARD length-scales, signal variance, noise variance) maximise the log
// marginal likelihood: NLopt LD_LBFGS on the analytic gradient (R&W eq. 5.9) in log space,
// from a default start plus seeded random restarts; the best optimum over all starts wins.
// The Cholesky factorisation adds escalating jitter when K is numerically singular
// (duplicate points, tiny noise) and records the jitter used.
#include <optional>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "campaign/surrogate/kernel.hpp"
#include "campaign/surrogate/prediction.hpp"
#include "campaign/surrogate/unit_box.hpp"

namespace lpbf::surrogate {

struct GpOptions {
  KernelKind kernel = KernelKind::Matern52;
  // Noise variance on the standardised scale. Unset: estimated within [min_noise, 1].
  // A deterministic solver still wants a small floor: it keeps K well conditioned.
  std::optional<double> fixed_noise_variance{};
  double min_noise_variance = 1e-10;
  int restarts = 6;                 // random starts besides the default one
  int max_evals_per_start = 300;
  unsigned seed = 1;
};

struct GpHyper {
  Eigen::VectorXd log_lengthscale;  // unit-box length-scales
  double log_signal_variance = 0;   // standardised scale
  double log_noise_variance = 0;
};

class GaussianProcess {
 public:
  // X: n x d physical inputs, y: n responses. `box` fixes the input scaling (default: the
  // data's bounding box).
  static GaussianProcess fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const GpOptions& options,
                             const std::optional<UnitBox>& box = std::nullopt);
  // Condition on data with given hyper-parameters, no optimisation (refits in CV, kriging
  // believer batches, reload). `jitter` < 0: escalate as needed; >= 0: use exactly this.
  static GaussianProcess condition(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, KernelKind kernel,
                                   const GpHyper& hyper, const UnitBox& box, double y_mean, double y_sd,
                                   double jitter = -1.0);

  Prediction predict(const Eigen::MatrixXd& X) const;
  // The same GP with one more observation, hyper-parameters and scaling unchanged.
  GaussianProcess with_point(const Eigen::VectorXd& x, double y) const;

  double log_marginal_likelihood() const { return lml_; }
  const GpHyper& hyper() const { return hyper_; }
  KernelKind kernel() const { return kernel_; }
  const UnitBox& box() const { return box_; }
  const Eigen::MatrixXd& training_x() const { return X_; }
  const Eigen::VectorXd& training_y() const { return y_; }
  double jitter() const { return jitter_; }
  double y_mean() const { return y_mean_; }
  double y_sd() const { return y_sd_; }

  nlohmann::json to_json() const;  // hyper-parameters, scaling, training data: enough to predict
  static GaussianProcess from_json(const nlohmann::json& j);

 private:
  KernelKind kernel_ = KernelKind::Matern52;
  UnitBox box_;
  GpHyper hyper_;
  Eigen::MatrixXd X_, U_;
  Eigen::VectorXd y_;
  double y_mean_ = 0, y_sd_ = 1, jitter_ = 0, lml_ = 0;
  Eigen::MatrixXd L_;  // lower Cholesky factor of K + (noise + jitter) I
  Eigen::VectorXd alpha_;
};

// Standardisation used by fit: mean and sample standard deviation (1 when the response is
// constant, so a flat response gives a flat model instead of a division by zero).
void standardise(const Eigen::VectorXd& y, double& mean, double& sd);

// Log marginal likelihood of standardised data ys at unit inputs U and its gradient with
// respect to theta = [log l_1..d, log s2, log noise]; exposed for the gradient test.
double gp_log_marginal_likelihood(KernelKind kernel, const Eigen::MatrixXd& U, const Eigen::VectorXd& ys,
                                  const Eigen::VectorXd& theta, Eigen::VectorXd* gradient);

}  // namespace lpbf::surrogate
