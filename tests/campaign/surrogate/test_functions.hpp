#pragma once
// Standard analytic test functions with published properties (Surjanovic & Bingham, Virtual
// Library of Simulation Experiments, sfu.ca/~ssurjano).
#include <cmath>
#include <numbers>

#include <Eigen/Dense>

namespace lpbf::surrogate::testing {

// Branin-Hoo on x1 in [-5, 10], x2 in [0, 15]; global minimum 0.397887 at (-pi, 12.275),
// (pi, 2.275), (9.42478, 2.475).
inline double branin(double x1, double x2) {
  const double pi = std::numbers::pi;
  const double b = 5.1 / (4 * pi * pi), c = 5 / pi, t = 1 / (8 * pi);
  return std::pow(x2 - b * x1 * x1 + c * x1 - 6, 2) + 10 * (1 - t) * std::cos(x1) + 10;
}

inline Eigen::VectorXd branin_rows(const Eigen::MatrixXd& X) {
  Eigen::VectorXd y(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) y[i] = branin(X(i, 0), X(i, 1));
  return y;
}

// Ishigami (Ishigami & Homma 1990), a = 7, b = 0.1, x_i uniform on [-pi, pi].
constexpr double kIshigamiA = 7.0, kIshigamiB = 0.1;
inline Eigen::VectorXd ishigami_rows(const Eigen::MatrixXd& X) {
  Eigen::VectorXd y(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    y[i] = std::sin(X(i, 0)) + kIshigamiA * std::pow(std::sin(X(i, 1)), 2) +
           kIshigamiB * std::pow(X(i, 2), 4) * std::sin(X(i, 0));
  return y;
}

// Analytic partial variances (Sobol' & Levitan 1999; Saltelli et al. 2008, sec. 4.5).
struct IshigamiIndices {
  double S[3], ST[3];
};
inline IshigamiIndices ishigami_indices() {
  const double a = kIshigamiA, b = kIshigamiB, pi4 = std::pow(std::numbers::pi, 4), pi8 = pi4 * pi4;
  const double V1 = 0.5 * std::pow(1 + b * pi4 / 5, 2), V2 = a * a / 8, V13 = b * b * pi8 * (1.0 / 18 - 1.0 / 50);
  const double V = V1 + V2 + V13;
  return {{V1 / V, V2 / V, 0.0}, {(V1 + V13) / V, V2 / V, V13 / V}};
}

}  // namespace lpbf::surrogate::testing
