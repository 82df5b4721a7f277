#include "campaign/surrogate/low_discrepancy.hpp"

#include <cmath>
#include <cstdint>

#include <boost/random/sobol.hpp>
#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::surrogate {

Eigen::MatrixXd sobol_points(std::size_t n, std::size_t dims, std::size_t skip) {
  if (dims == 0 || dims > 3667) throw Error(fmt::format("Sobol' sequence: dimension {} outside 1..3667", dims));
  // 32-bit words: every point is an exact binary fraction k / 2^32.
  boost::random::sobol_engine<std::uint_least32_t, 32, boost::random::default_sobol_table> gen(dims);
  gen.discard(static_cast<boost::uintmax_t>(skip) * dims);
  Eigen::MatrixXd P(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(dims));
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (Eigen::Index d = 0; d < P.cols(); ++d) P(i, d) = std::ldexp(static_cast<double>(gen()), -32);
  return P;
}

}  // namespace lpbf::surrogate
