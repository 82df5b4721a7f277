#pragma once
// Stationary anisotropic (ARD) covariance kernels on unit-box inputs:
//   squared exponential  k = s2 exp(-r^2/2)
//   Matern 5/2           k = s2 (1 + sqrt5 r + 5 r^2/3) exp(-sqrt5 r)
// with r^2 = sum_d ((u_d - u'_d)/l_d)^2 (Rasmussen & Williams 2006, eqs. 4.9 and 4.17).
#include <string>

#include <Eigen/Dense>

namespace lpbf::surrogate {

enum class KernelKind { SquaredExponential, Matern52 };

std::string kernel_name(KernelKind k);           // "squared_exponential" | "matern52"
KernelKind kernel_from_name(const std::string& name);  // throws lpbf::Error listing the choices

// Cross-covariance between the rows of A (m x d) and B (n x d): m x n.
Eigen::MatrixXd kernel_matrix(KernelKind kind, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                              const Eigen::VectorXd& lengthscale, double signal_variance);

// The factor g(r) with dk/d(log l_d) = g(r) * ((u_d - u'_d)/l_d)^2, for the training matrix:
// SE g = k, Matern 5/2 g = s2 (5/3)(1 + sqrt5 r) exp(-sqrt5 r). Finite at r = 0.
Eigen::MatrixXd kernel_lengthscale_factor(KernelKind kind, const Eigen::MatrixXd& U,
                                          const Eigen::VectorXd& lengthscale, double signal_variance);

}  // namespace lpbf::surrogate
