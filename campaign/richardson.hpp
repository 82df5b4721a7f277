#pragma once
// Observed order of convergence and Richardson extrapolation of a quantity computed at three
// spacings h1 < h2 < h3 (any ratios), after Celik et al. 2008, "Procedure for estimation and
// reporting of uncertainty due to discretization in CFD applications", J. Fluids Eng. 130,
// 078001 (the ASME V&V 20 procedure, with Roache's grid convergence index):
//   f(h) = f0 + C h^p  =>  (f3 - f2) / (f2 - f1) = (r31^p - r21^p) / (r21^p - 1),  r_ij = h_i / h_j,
// solved for p (the right side rises monotonically from 0 to infinity as p runs over the reals),
// then f0 = f1 + (f1 - f2) / (r21^p - 1) and GCI_fine = 1.25 |(f1 - f2) / f1| / (r21^p - 1).
#include <optional>
#include <string>

namespace lpbf::campaign {

struct Convergence {
  // monotone: differences shrink with h (p > 0, f0 given); divergent: they grow (p <= 0);
  // oscillatory: the differences change sign (no order); converged: all three equal;
  // undefined: exactly one difference is zero (to 1e-12 relative), a value is missing, or the
  // ratio of differences needs |p| >= 50.
  std::string behaviour;
  std::optional<double> order;          // observed p
  std::optional<double> extrapolated;   // f0 (monotone only)
  std::optional<double> gci_fine;       // relative uncertainty of f1 (monotone only)
};

// h and f ordered finest first: h1 < h2 < h3.
Convergence richardson(const double h[3], const std::optional<double> f[3]);

}  // namespace lpbf::campaign
