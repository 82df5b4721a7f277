#include "solver/dem/superquadric.hpp"

#include <algorithm>
#include <numbers>

namespace lpbf::dem {

Eigen::Vector3d support_point(const Superquadric& s, const Eigen::Vector3d& d) {
  const double ax[3] = {s.a, s.b, s.c};
  Eigen::Vector3d x;
  if (s.m == 2.0) {
    // ellipsoid: x = A^2 d / |A d|
    const Eigen::Vector3d ad(s.a * d.x(), s.b * d.y(), s.c * d.z());
    const double n = ad.norm();
    for (int i = 0; i < 3; ++i) x[i] = ax[i] * ad[i] / n;
    return x;
  }
  const double q = s.m / (s.m - 1.0);
  // Normalise by the largest |a_i d_i| so the powers cannot underflow at large q.
  double w[3], wmax = 0;
  for (int i = 0; i < 3; ++i) wmax = std::max(wmax, w[i] = std::abs(ax[i] * d[i]));
  double sum = 0, wq1[3];
  for (int i = 0; i < 3; ++i) {
    wq1[i] = pow_pos(w[i] / wmax, q - 1.0);
    sum += wq1[i] * (w[i] / wmax);
  }
  const double norm_q1 = pow_pos(sum, (q - 1.0) / q);  // ||w/wmax||_q^(q-1)
  for (int i = 0; i < 3; ++i) x[i] = std::copysign(ax[i] * wq1[i] / norm_q1, d[i]);
  return x;
}

double volume(const Superquadric& s) {
  const double m = s.m;
  const double g1 = std::tgamma(1.0 + 1.0 / m);
  return 8.0 * s.a * s.b * s.c * g1 * g1 * g1 / std::tgamma(1.0 + 3.0 / m);
}

double inertia_coefficient(double m) {
  return std::tgamma(3.0 / m) * std::tgamma(1.0 + 3.0 / m) / (std::tgamma(1.0 / m) * std::tgamma(1.0 + 5.0 / m));
}

Eigen::Vector3d principal_inertia(const Superquadric& s, double density_kg_per_m3) {
  const double mc = density_kg_per_m3 * volume(s) * inertia_coefficient(s.m);
  return {mc * (s.b * s.b + s.c * s.c), mc * (s.a * s.a + s.c * s.c), mc * (s.a * s.a + s.b * s.b)};
}

double bounding_radius(const Superquadric& s) {
  const double amax = std::max({s.a, s.b, s.c});
  if (s.m == 2.0) return amax;
  const double q = 2.0 * s.m / (s.m - 2.0);
  const double sum = pow_pos(s.a / amax, q) + pow_pos(s.b / amax, q) + pow_pos(s.c / amax, q);
  return amax * pow_pos(sum, 1.0 / q);
}

double equivalent_radius(const Superquadric& s) {
  return std::cbrt(3.0 * volume(s) / (4.0 * std::numbers::pi));
}

std::vector<Eigen::Vector3d> surface_points(const Superquadric& s, int n) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(n, 0)));
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * k;
    const Eigen::Vector3d d(r * std::cos(phi), r * std::sin(phi), z);
    out.push_back(d / gauge(s, d));
  }
  return out;
}

}  // namespace lpbf::dem
