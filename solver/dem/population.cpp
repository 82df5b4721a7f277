#include "solver/dem/population.hpp"

#include <cmath>
#include <numbers>

namespace lpbf::dem {

Eigen::Quaterniond Rng::rotation() {
  const double u1 = uniform(), u2 = uniform(), u3 = uniform();
  const double s1 = std::sqrt(1 - u1), s2 = std::sqrt(u1), t = 2 * std::numbers::pi;
  return Eigen::Quaterniond(s2 * std::cos(t * u3), s1 * std::sin(t * u2), s1 * std::cos(t * u2), s2 * std::sin(t * u3));
}

SampledGrain sample_grain(const PowderSpec& spec, Rng& rng) {
  const double a = 0.5 * rng.uniform(spec.diameter_min_m, spec.diameter_max_m);
  const double b = a * rng.uniform(spec.aspect_min, spec.aspect_max);
  const double c = a * rng.uniform(spec.aspect_min, spec.aspect_max);
  const double m = rng.uniform(spec.shape_min, spec.shape_max);
  const Eigen::Quaterniond q = rng.rotation();
  return {{a, b, c, m}, q};
}

double mean_grain_volume(const PowderSpec& spec) {
  // E[a^3] for d uniform: (d2^4 - d1^4) / (4 (d2 - d1)) / 8; E[b/a] E[c/a] independent.
  const double d1 = spec.diameter_min_m, d2 = spec.diameter_max_m;
  const double ea3 = d2 > d1 ? (std::pow(d2, 4) - std::pow(d1, 4)) / (4 * (d2 - d1)) / 8 : std::pow(0.5 * d1, 3);
  const double easp = 0.5 * (spec.aspect_min + spec.aspect_max);
  // the m-dependent factor V(1,1,1,m) averaged over m (Simpson, smooth in m)
  const int n = 16;
  double f = 0;
  for (int k = 0; k <= n; ++k) {
    const double m = spec.shape_min + (spec.shape_max - spec.shape_min) * k / n;
    const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    f += w * volume({1, 1, 1, m});
  }
  f /= 3.0 * n;
  return ea3 * easp * easp * f;
}

}  // namespace lpbf::dem
