#include "solver/dem/contact_law.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::dem {

double damping_ratio_zero_overlap(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

double restitution_clamped(double zeta) {
  // Overlap x'' + 2 zeta x' + x = 0 (omega_0 = 1), x(0) = 0, x'(0) = 1:
  //   x = e^{-zeta t} sin(w t)/w,  w = sqrt(1 - zeta^2).
  // The force x + 2 zeta x' first vanishes at w t = pi - atan2(2 zeta w, 1 - 2 zeta^2); after
  // that the grains separate at constant speed -x'.
  const double w = std::sqrt(1.0 - zeta * zeta);
  const double theta = std::numbers::pi - std::atan2(2.0 * zeta * w, 1.0 - 2.0 * zeta * zeta);
  const double t = theta / w;
  return -std::exp(-zeta * t) * (std::cos(theta) - zeta * std::sin(theta) / w);
}

double damping_ratio_for_restitution(double e, bool clamp_tension) {
  if (!(e > 0 && e <= 1)) throw Error(fmt::format("powder.restitution = {}: expected 0 < e <= 1", e));
  if (!clamp_tension) return damping_ratio_zero_overlap(e);
  if (e == 1.0) return 0.0;
  // e_clamp falls monotonically from 1 (zeta = 0) towards 0 as zeta -> 1: bisect.
  double lo = 0, hi = 0.999;
  if (restitution_clamped(hi) > e)
    throw Error(fmt::format("powder.restitution = {} is below what an underdamped clamped contact can give ({:.3g})",
                            e, restitution_clamped(hi)));
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    (restitution_clamped(mid) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double contact_time(double k, double m_eff, double zeta) {
  return std::numbers::pi / (std::sqrt(k / m_eff) * std::sqrt(1.0 - zeta * zeta));
}

ContactLoad contact_force(const ContactLaw& law, const ContactPoint& cp, const Eigen::Vector3d& v_rel,
                          const Eigen::Vector3d& w_rel, double m_eff, double r_eff, double dt, ContactHistory& h) {
  Eigen::Vector3d& xi = h.xi;
  const Eigen::Vector3d& n = cp.normal;
  const double kn = law.stiffness_N_per_m;
  const double gamma_n = 2.0 * law.damping_ratio * std::sqrt(m_eff * kn);
  const double vn = v_rel.dot(n);  // > 0: separating
  double fn = kn * cp.overlap - gamma_n * vn;
  if (law.clamp_tension) fn = std::max(fn, 0.0);

  // Tangential spring: keep its length, turn it into the current tangent plane, then load it.
  const double kt = law.tangential_ratio * kn, gamma_t = law.tangential_ratio * gamma_n;
  const Eigen::Vector3d vt = v_rel - vn * n;
  const double len = xi.norm();
  if (len > 0) {
    Eigen::Vector3d t = xi - xi.dot(n) * n;
    const double tl = t.norm();
    xi = tl > 0 ? Eigen::Vector3d(t * (len / tl)) : Eigen::Vector3d::Zero();
  }
  xi += vt * dt;
  Eigen::Vector3d ft = -kt * xi - gamma_t * vt;
  const double limit = law.friction * std::max(fn, 0.0);
  const double ftn = ft.norm();
  if (ftn > limit) {
    if (limit > 0 && ftn > 0) {
      ft *= limit / ftn;
      xi = -(ft + gamma_t * vt) / kt;  // the spring holds what friction allows
    } else {
      ft.setZero();
      xi.setZero();
    }
  }
  double f_coh = 0;
  if (law.cohesion_J_per_m3 > 0) f_coh = law.cohesion_J_per_m3 * 2.0 * std::numbers::pi * r_eff * cp.overlap;
  h.elastic_J = 0.5 * kn * cp.overlap * cp.overlap + 0.5 * kt * xi.squaredNorm();

  Eigen::Vector3d couple = Eigen::Vector3d::Zero();
  if (law.rolling_friction > 0) {
    const double kr = 2.25 * kn * law.rolling_friction * law.rolling_friction * r_eff * r_eff;
    h.rolling -= kr * dt * w_rel;
    const double cap = law.rolling_friction * r_eff * std::max(fn, 0.0);
    const double mag = h.rolling.norm();
    if (mag > cap) h.rolling *= mag > 0 ? cap / mag : 0.0;
    couple = h.rolling;
    h.elastic_J += 0.5 * h.rolling.squaredNorm() / kr;
  }
  return {(fn - f_coh) * n + ft, couple};
}

}  // namespace lpbf::dem
