#include "campaign/richardson.hpp"

#include <algorithm>
#include <cmath>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace {

// (r31^p - r21^p) / (r21^p - 1) with a_ij = ln r_ij, finite through p = 0 (limit a32 / a21).
double ratio_of_differences(double p, double a21, double a31) {
  if (std::abs(p * a21) < 1e-12) return (a31 - a21) / a21;
  return (std::exp(p * a31) - std::exp(p * a21)) / std::expm1(p * a21);
}

}  // namespace

Convergence richardson(const double h[3], const std::optional<double> f[3]) {
  if (!(h[0] > 0.0 && h[0] < h[1] && h[1] < h[2])) throw Error("richardson: spacings must satisfy 0 < h1 < h2 < h3");
  Convergence c;
  if (!f[0] || !f[1] || !f[2]) {
    c.behaviour = "undefined";
    return c;
  }
  double e21 = *f[1] - *f[0], e32 = *f[2] - *f[1];
  // Differences at round-off level are no differences (a lattice-quantised extent repeats
  // its value up to the last bit).
  const double scale = std::max({std::abs(*f[0]), std::abs(*f[1]), std::abs(*f[2])});
  if (std::abs(e21) <= 1e-12 * scale) e21 = 0.0;
  if (std::abs(e32) <= 1e-12 * scale) e32 = 0.0;
  if (e21 == 0.0 && e32 == 0.0) {
    c.behaviour = "converged";
    c.extrapolated = *f[0];
    c.gci_fine = 0.0;
    return c;
  }
  if (e21 == 0.0 || e32 == 0.0) {
    c.behaviour = "undefined";
    return c;
  }
  const double R = e32 / e21;
  if (R < 0.0) {
    c.behaviour = "oscillatory";
    return c;
  }
  const double a21 = std::log(h[1] / h[0]), a31 = std::log(h[2] / h[0]);
  // Bisection: the ratio is increasing in p; [-50, 50] covers every order a spacing series of
  // ratio >= 1.01 can resolve in double precision.
  double lo = -50.0, hi = 50.0;
  if (R <= ratio_of_differences(lo, a21, a31)) hi = lo;
  else if (R >= ratio_of_differences(hi, a21, a31)) lo = hi;
  for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
    const double m = 0.5 * (lo + hi);
    (ratio_of_differences(m, a21, a31) < R ? lo : hi) = m;
  }
  const double p = 0.5 * (lo + hi);
  if (std::abs(p) >= 50.0) {   // the ratio is beyond any order the series can resolve
    c.behaviour = "undefined";
    return c;
  }
  c.order = p;
  if (p <= 0.0) {
    c.behaviour = "divergent";
    return c;
  }
  c.behaviour = "monotone";
  const double denom = std::expm1(p * a21);   // r21^p - 1
  c.extrapolated = *f[0] - e21 / denom;
  if (*f[0] != 0.0) c.gci_fine = 1.25 * std::abs(e21 / *f[0]) / denom;
  return c;
}

}  // namespace lpbf::campaign
