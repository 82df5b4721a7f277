#pragma once
// Variance-based global sensitivity: first-order S_i and total ST_i Sobol' indices of a
// function of independent inputs, uniform over a box, by the Saltelli (2010) sampling scheme:
// A, B (N x d, from a 2d-dimensional Sobol' sequence) and A_B^(i) (A with column i from B),
// N (d + 2) evaluations.
//   S_i  = mean(f(B) (f(A_B^i) - f(A))) / V         (Saltelli et al. 2010, Table 2 (b))
//   ST_i = mean((f(A) - f(A_B^i))^2) / (2 V)         (Jansen 1999, Table 2 (f))
// V = variance of f over A and B together. 95 % intervals by bootstrap over the N rows.
#include <cstddef>
#include <functional>

#include <Eigen/Dense>

#include "campaign/surrogate/unit_box.hpp"

namespace lpbf::surrogate {

// Evaluates f at every row of a physical-unit matrix.
using BatchFunction = std::function<Eigen::VectorXd(const Eigen::MatrixXd&)>;

struct SobolIndices {
  Eigen::VectorXd first, total;            // per input
  Eigen::VectorXd first_ci95, total_ci95;  // half-widths (1.96 bootstrap sd)
  double variance = 0;
  std::size_t base_samples = 0, evaluations = 0;
};

SobolIndices sobol_indices(const BatchFunction& f, const UnitBox& box, std::size_t base_samples = 8192,
                           int bootstrap = 200, unsigned seed = 1);

}  // namespace lpbf::surrogate
