#include "campaign/surrogate/kernel.hpp"

#include <cmath>

#include "solver/base/error.hpp"

namespace lpbf::surrogate {

namespace {

const double kSqrt5 = std::sqrt(5.0);

// Scaled squared distances r^2 between rows of A and rows of B.
Eigen::MatrixXd scaled_sq_dist(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& l) {
  const Eigen::MatrixXd As = A.array().rowwise() / l.transpose().array();
  const Eigen::MatrixXd Bs = B.array().rowwise() / l.transpose().array();
  Eigen::MatrixXd r2(A.rows(), B.rows());
  // Direct differences rather than |a|^2 + |b|^2 - 2ab: the expansion loses the small
  // distances between close points to cancellation, which the variance near data needs.
  for (Eigen::Index j = 0; j < Bs.rows(); ++j)
    r2.col(j) = (As.rowwise() - Bs.row(j)).rowwise().squaredNorm();
  return r2;
}

}  // namespace

std::string kernel_name(KernelKind k) {
  return k == KernelKind::SquaredExponential ? "squared_exponential" : "matern52";
}

KernelKind kernel_from_name(const std::string& name) {
  if (name == "squared_exponential" || name == "se") return KernelKind::SquaredExponential;
  if (name == "matern52") return KernelKind::Matern52;
  throw Error("unknown kernel '" + name + "': expected \"squared_exponential\" or \"matern52\"");
}

Eigen::MatrixXd kernel_matrix(KernelKind kind, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::VectorXd& lengthscale, double signal_variance) {
  const Eigen::MatrixXd r2 = scaled_sq_dist(A, B, lengthscale);
  if (kind == KernelKind::SquaredExponential) return signal_variance * (-0.5 * r2.array()).exp().matrix();
  const Eigen::ArrayXXd s5r = kSqrt5 * r2.array().sqrt();
  return signal_variance * ((1.0 + s5r + s5r.square() / 3.0) * (-s5r).exp()).matrix();
}

Eigen::MatrixXd kernel_lengthscale_factor(KernelKind kind, const Eigen::MatrixXd& U,
                                          const Eigen::VectorXd& lengthscale, double signal_variance) {
  const Eigen::MatrixXd r2 = scaled_sq_dist(U, U, lengthscale);
  if (kind == KernelKind::SquaredExponential) return signal_variance * (-0.5 * r2.array()).exp().matrix();
  const Eigen::ArrayXXd s5r = kSqrt5 * r2.array().sqrt();
  return signal_variance * ((5.0 / 3.0) * (1.0 + s5r) * (-s5r).exp()).matrix();
}

}  // namespace lpbf::surrogate
