#include "campaign/surrogate/gaussian_process.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <fmt/core.h>
#include <nlopt.hpp>

#include "solver/base/error.hpp"

namespace lpbf::surrogate {

namespace {

// Hyper-parameter box in log space. Length-scales are in unit-box coordinates: below 0.01 a
// GP on tens of points is interpolating noise; above 30 the input is effectively linear.
// The signal variance is on the standardised scale, so ~1 is expected.
constexpr double kMinLengthscale = 1e-2, kMaxLengthscale = 30.0;
constexpr double kMinSignal = 1e-3, kMaxSignal = 1e4;
constexpr double kMaxNoise = 1.0;
// Jitter escalation: from 1e-12 of the mean diagonal by factors of 10, giving up at 1e-3
// (beyond that the "jitter" would be a noise model nobody asked for).
constexpr double kFirstJitter = 1e-12, kLastJitter = 1e-3;

struct Factor {
  Eigen::MatrixXd L;
  double jitter = 0;
};

// A pivot L_ii^2 is the variance of point i given the earlier points; one at the level of
// rounding (duplicate points, no noise) makes the factor meaningless even when LLT "succeeds".
constexpr double kMinPivotRelative = 100 * std::numeric_limits<double>::epsilon();

bool factor_with(const Eigen::MatrixXd& Kn, double jitter, Eigen::MatrixXd& L) {
  Eigen::MatrixXd A = Kn;
  A.diagonal().array() += jitter;
  Eigen::LLT<Eigen::MatrixXd> llt(A);
  if (llt.info() != Eigen::Success) return false;
  L = llt.matrixL();
  return L.allFinite() && (L.diagonal().array().square() > kMinPivotRelative * A.diagonal().mean()).all();
}

// Cholesky of Kn (covariance + noise on the diagonal). fixed_jitter >= 0 reproduces a stored
// factorisation exactly; otherwise jitter escalates until the factor exists.
std::optional<Factor> factorise(const Eigen::MatrixXd& Kn, double fixed_jitter) {
  Factor f;
  if (fixed_jitter >= 0) {
    if (!factor_with(Kn, fixed_jitter, f.L)) return std::nullopt;
    f.jitter = fixed_jitter;
    return f;
  }
  if (factor_with(Kn, 0.0, f.L)) return f;
  const double scale = Kn.diagonal().mean();
  for (double j = kFirstJitter * scale; j <= kLastJitter * scale * 1.0000001; j *= 10.0)
    if (factor_with(Kn, j, f.L)) {
      f.jitter = j;
      return f;
    }
  return std::nullopt;
}

// alpha = K^-1 ys and the log marginal likelihood from the Cholesky factor (R&W Alg. 2.1).
double solve_alpha(const Eigen::MatrixXd& Lm, const Eigen::VectorXd& ys, Eigen::VectorXd& alpha) {
  const auto L = Lm.triangularView<Eigen::Lower>();
  alpha = L.transpose().solve(L.solve(ys));
  return -0.5 * ys.dot(alpha) - Lm.diagonal().array().log().sum() -
         0.5 * static_cast<double>(ys.size()) * std::log(2.0 * std::numbers::pi);
}

Eigen::VectorXd lengthscales(const Eigen::VectorXd& theta, Eigen::Index d) { return theta.head(d).array().exp(); }

Eigen::MatrixXd covariance_with_noise(KernelKind kernel, const Eigen::MatrixXd& U, const Eigen::VectorXd& l,
                                      double s2, double n2) {
  Eigen::MatrixXd K = kernel_matrix(kernel, U, U, l, s2);
  K.diagonal().array() += n2;
  return K;
}

struct HyperFit {
  KernelKind kernel;
  const Eigen::MatrixXd* U;
  const Eigen::VectorXd* ys;
  std::optional<double> fixed_log_noise;
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_theta;

  Eigen::VectorXd full(const std::vector<double>& p) const {
    Eigen::VectorXd theta(U->cols() + 2);
    for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(p.size()); ++i) theta[i] = p[static_cast<std::size_t>(i)];
    if (fixed_log_noise) theta[theta.size() - 1] = *fixed_log_noise;
    return theta;
  }
};

// NLopt minimises: return -LML and its gradient; remember the best point ever evaluated so
// that a start ending in a roundoff exception still contributes what it found.
double negative_lml(const std::vector<double>& p, std::vector<double>& grad, void* data) {
  auto* h = static_cast<HyperFit*>(data);
  const Eigen::VectorXd theta = h->full(p);
  Eigen::VectorXd g;
  const double lml = gp_log_marginal_likelihood(h->kernel, *h->U, *h->ys, theta, grad.empty() ? nullptr : &g);
  if (!std::isfinite(lml)) {
    for (auto& gi : grad) gi = 0.0;
    return 1e300;
  }
  for (std::size_t i = 0; i < grad.size(); ++i) grad[i] = -g[static_cast<Eigen::Index>(i)];
  if (-lml < h->best) {
    h->best = -lml;
    h->best_theta = theta;
  }
  return -lml;
}

}  // namespace

void standardise(const Eigen::VectorXd& y, double& mean, double& sd) {
  mean = y.mean();
  sd = y.size() > 1 ? std::sqrt((y.array() - mean).square().sum() / static_cast<double>(y.size() - 1)) : 0.0;
  if (!(sd > 1e-300) || !(sd > 1e-14 * std::abs(mean))) sd = 1.0;
}

double gp_log_marginal_likelihood(KernelKind kernel, const Eigen::MatrixXd& U, const Eigen::VectorXd& ys,
                                  const Eigen::VectorXd& theta, Eigen::VectorXd* gradient) {
  const Eigen::Index n = U.rows(), d = U.cols();
  const Eigen::VectorXd l = lengthscales(theta, d);
  const double s2 = std::exp(theta[d]), n2 = std::exp(theta[d + 1]);
  const auto f = factorise(covariance_with_noise(kernel, U, l, s2, n2), -1.0);
  if (!f) return -std::numeric_limits<double>::infinity();
  Eigen::VectorXd alpha;
  const double lml = solve_alpha(f->L, ys, alpha);
  if (gradient) {
    const auto L = f->L.triangularView<Eigen::Lower>();
    // dLML/dtheta_j = 1/2 tr((alpha alpha^T - K^-1) dK/dtheta_j)   (R&W eq. 5.9)
    Eigen::MatrixXd Kinv = Eigen::MatrixXd::Identity(n, n);
    L.solveInPlace(Kinv);
    L.transpose().solveInPlace(Kinv);
    const Eigen::MatrixXd W = alpha * alpha.transpose() - Kinv;
    const Eigen::MatrixXd G = kernel_lengthscale_factor(kernel, U, l, s2);
    gradient->resize(d + 2);
    for (Eigen::Index k = 0; k < d; ++k) {
      const Eigen::ArrayXd uk = U.col(k).array() / l[k];
      Eigen::ArrayXXd D2(n, n);
      for (Eigen::Index j = 0; j < n; ++j) D2.col(j) = (uk - uk[j]).square();
      (*gradient)[k] = 0.5 * (W.array() * G.array() * D2).sum();
    }
    const Eigen::MatrixXd Kf = kernel_matrix(kernel, U, U, l, s2);
    (*gradient)[d] = 0.5 * (W.array() * Kf.array()).sum();
    (*gradient)[d + 1] = 0.5 * n2 * W.trace();
  }
  return lml;
}

GaussianProcess GaussianProcess::fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const GpOptions& opt,
                                     const std::optional<UnitBox>& box_in) {
  if (X.rows() != y.size()) throw Error(fmt::format("GP fit: {} input rows but {} responses", X.rows(), y.size()));
  if (X.rows() < 2) throw Error(fmt::format("GP fit: needs at least 2 training points, got {}", X.rows()));
  if (!X.allFinite() || !y.allFinite()) throw Error("GP fit: training data contain NaN or infinite values");
  const UnitBox box = box_in ? *box_in : UnitBox::around(X);
  const Eigen::MatrixXd U = box.to_unit(X);
  double mean = 0, sd = 1;
  standardise(y, mean, sd);
  const Eigen::VectorXd ys = (y.array() - mean) / sd;
  const Eigen::Index d = X.cols();

  const double min_noise = opt.fixed_noise_variance ? *opt.fixed_noise_variance : opt.min_noise_variance;
  if (!(min_noise > 0)) throw Error("GP fit: the noise variance must be > 0 (use a small floor such as 1e-10)");
  HyperFit h{opt.kernel, &U, &ys, std::nullopt, std::numeric_limits<double>::infinity(), {}};
  if (opt.fixed_noise_variance) h.fixed_log_noise = std::log(*opt.fixed_noise_variance);
  const auto n_free = static_cast<unsigned>(d + (opt.fixed_noise_variance ? 1 : 2));

  std::vector<double> lo(n_free), hi(n_free);
  for (Eigen::Index k = 0; k < d; ++k) {
    lo[static_cast<std::size_t>(k)] = std::log(kMinLengthscale);
    hi[static_cast<std::size_t>(k)] = std::log(kMaxLengthscale);
  }
  lo[static_cast<std::size_t>(d)] = std::log(kMinSignal);
  hi[static_cast<std::size_t>(d)] = std::log(kMaxSignal);
  if (!opt.fixed_noise_variance) {
    lo[static_cast<std::size_t>(d + 1)] = std::log(min_noise);
    hi[static_cast<std::size_t>(d + 1)] = std::log(std::max(kMaxNoise, 10 * min_noise));
  }

  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  auto draw = [&](double a, double b) { return a + (b - a) * unif(rng); };
  for (int start = 0; start <= opt.restarts; ++start) {
    std::vector<double> p(n_free);
    for (Eigen::Index k = 0; k < d; ++k)
      p[static_cast<std::size_t>(k)] = start == 0 ? std::log(0.3) : draw(std::log(0.05), std::log(3.0));
    p[static_cast<std::size_t>(d)] = start == 0 ? 0.0 : draw(std::log(0.3), std::log(3.0));
    if (!opt.fixed_noise_variance)
      p[static_cast<std::size_t>(d + 1)] =
          start == 0 ? std::max(std::log(1e-6), lo.back()) : draw(lo.back(), std::log(1e-1));
    nlopt::opt o(nlopt::LD_LBFGS, n_free);
    o.set_lower_bounds(lo);
    o.set_upper_bounds(hi);
    o.set_min_objective(negative_lml, &h);
    o.set_maxeval(opt.max_evals_per_start);
    o.set_xtol_rel(1e-6);
    o.set_ftol_rel(1e-10);
    double value = 0;
    try {
      o.optimize(p, value);
    } catch (const std::exception&) {
      // roundoff_limited and friends: h.best already holds the best point this start reached.
    }
  }
  if (!std::isfinite(h.best))
    throw Error("GP fit: the covariance matrix could not be factorised for any hyper-parameters tried "
                "(are the training inputs all identical?)");
  GpHyper hyper{h.best_theta.head(d), h.best_theta[d], h.best_theta[d + 1]};
  return condition(X, y, opt.kernel, hyper, box, mean, sd);
}

GaussianProcess GaussianProcess::condition(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, KernelKind kernel,
                                           const GpHyper& hyper, const UnitBox& box, double y_mean, double y_sd,
                                           double jitter) {
  GaussianProcess gp;
  gp.kernel_ = kernel;
  gp.box_ = box;
  gp.hyper_ = hyper;
  gp.X_ = X;
  gp.U_ = box.to_unit(X);
  gp.y_ = y;
  gp.y_mean_ = y_mean;
  gp.y_sd_ = y_sd;
  const Eigen::VectorXd l = hyper.log_lengthscale.array().exp();
  const double s2 = std::exp(hyper.log_signal_variance), n2 = std::exp(hyper.log_noise_variance);
  const auto f = factorise(covariance_with_noise(kernel, gp.U_, l, s2, n2), jitter);
  if (!f)
    throw Error(fmt::format("GP: covariance not positive definite even with jitter {:g} x mean diagonal", kLastJitter));
  gp.L_ = f->L;
  gp.jitter_ = f->jitter;
  const Eigen::VectorXd ys = (y.array() - y_mean) / y_sd;
  gp.lml_ = solve_alpha(gp.L_, ys, gp.alpha_);
  return gp;
}

Prediction GaussianProcess::predict(const Eigen::MatrixXd& X) const {
  if (X.cols() != U_.cols())
    throw Error(fmt::format("GP predict: {} inputs given, the model has {}", X.cols(), U_.cols()));
  const Eigen::MatrixXd Uq = box_.to_unit(X);
  const Eigen::VectorXd l = hyper_.log_lengthscale.array().exp();
  const double s2 = std::exp(hyper_.log_signal_variance);
  Prediction p{Eigen::VectorXd(X.rows()), Eigen::VectorXd(X.rows())};
  const auto L = L_.triangularView<Eigen::Lower>();
  // Blocks bound the m x n cross-covariance held at once for large grids.
  constexpr Eigen::Index kBlock = 2048;
  for (Eigen::Index b = 0; b < Uq.rows(); b += kBlock) {
    const Eigen::Index m = std::min(kBlock, Uq.rows() - b);
    const Eigen::MatrixXd Ks = kernel_matrix(kernel_, Uq.middleRows(b, m), U_, l, s2);
    const Eigen::MatrixXd V = L.solve(Ks.transpose());
    p.mean.segment(b, m) = (Ks * alpha_).array() * y_sd_ + y_mean_;
    p.variance.segment(b, m) = ((s2 - V.colwise().squaredNorm().transpose().array()).max(0.0)) * (y_sd_ * y_sd_);
  }
  return p;
}

GaussianProcess GaussianProcess::with_point(const Eigen::VectorXd& x, double y) const {
  Eigen::MatrixXd X(X_.rows() + 1, X_.cols());
  X << X_, x.transpose();
  Eigen::VectorXd yy(y_.size() + 1);
  yy << y_, y;
  return condition(X, yy, kernel_, hyper_, box_, y_mean_, y_sd_);
}

nlohmann::json GaussianProcess::to_json() const {
  const Eigen::VectorXd l = hyper_.log_lengthscale.array().exp();
  return {
      {"kernel", kernel_name(kernel_)},
      {"log_lengthscale", vector_to_json(hyper_.log_lengthscale)},
      {"log_signal_variance", hyper_.log_signal_variance},
      {"log_noise_variance", hyper_.log_noise_variance},
      {"lengthscale_unit_box", vector_to_json(l)},
      {"signal_variance_standardised", std::exp(hyper_.log_signal_variance)},
      {"noise_variance_standardised", std::exp(hyper_.log_noise_variance)},
      {"jitter", jitter_},
      {"log_marginal_likelihood", lml_},
      {"y_mean", y_mean_},
      {"y_sd", y_sd_},
      {"scaling", box_.to_json()},
      {"x", matrix_to_json(X_)},
      {"y", vector_to_json(y_)},
  };
}

GaussianProcess GaussianProcess::from_json(const nlohmann::json& j) {
  for (const char* key : {"kernel", "log_lengthscale", "log_signal_variance", "log_noise_variance", "jitter", "y_mean",
                          "y_sd", "scaling", "x", "y"})
    if (!j.contains(key)) throw Error(fmt::format("surrogate model JSON: GP lacks '{}'", key));
  const Eigen::MatrixXd X = matrix_from_json(j["x"], "x");
  const Eigen::VectorXd y = vector_from_json(j["y"], "y");
  GpHyper hyper{vector_from_json(j["log_lengthscale"], "log_lengthscale"), j["log_signal_variance"].get<double>(),
                j["log_noise_variance"].get<double>()};
  if (hyper.log_lengthscale.size() != X.cols() || X.rows() != y.size())
    throw Error("surrogate model JSON: GP length-scales, inputs and responses disagree in size");
  return condition(X, y, kernel_from_name(j["kernel"].get<std::string>()), hyper, UnitBox::from_json(j["scaling"]),
                   j["y_mean"].get<double>(), j["y_sd"].get<double>(), j["jitter"].get<double>());
}

}  // namespace lpbf::surrogate
