#pragma once
// Sobol' points in the unit box from Boost.Random's generator (Joe & Kuo 2008 direction
// numbers, unscrambled). Used for Saltelli sampling, acquisition candidates and multistarts.
#include <cstddef>

#include <Eigen/Dense>

namespace lpbf::surrogate {

// n points (rows) of dimension dims, after skipping the first `skip` points (the first point
// of the sequence is the origin; skipping it avoids a corner sample).
Eigen::MatrixXd sobol_points(std::size_t n, std::size_t dims, std::size_t skip = 1);

}  // namespace lpbf::surrogate
