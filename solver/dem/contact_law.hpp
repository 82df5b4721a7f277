#pragma once
// Linear spring-dashpot contact with Coulomb friction (Cundall & Strack 1979; physics.md 9.1):
//   F_n = k_n delta - gamma_n v_n,     gamma_n = 2 zeta sqrt(m* k_n)
//   F_t = -k_t xi - gamma_t v_t,       |F_t| <= mu F_n (xi rescaled while sliding)
// with k_t = (2/7) k_n and gamma_t = (2/7) gamma_n, which give spheres the same period and
// damping ratio in the tangential as in the normal mode.
//
// End-of-contact rule: the normal force is clamped at zero (no tension), so a contact stops
// pushing before the overlap has returned to zero. With the textbook damping ratio
// zeta = -ln e / sqrt(pi^2 + ln^2 e) the clamp raises the restitution from e to e_clamp(zeta)
// (0.550 for e = 0.5; Schwager & Poeschel 2007). The code therefore calibrates zeta so that the
// clamped oscillator returns exactly the requested e (damping_ratio_for_restitution); the
// unclamped rule is kept as an option for the verification test.
//
// Rolling and twisting resistance, EPSD2 (Wensrich & Katterfeld 2012, Powder Technol. 217,
// 409; LIGGGHTS `rolling_friction epsd2`): a rotational spring M -= k_r w_rel dt with
// k_r = 2.25 k_n mu_r^2 R*^2, capped at |M| <= mu_r R* F_n, here acting on the whole relative
// rotation (rolling and twisting). Rigid point contacts cannot resist rolling: a near-round
// grain rocking on the plate rolls without slip and keeps its energy, and a grain spinning
// about the contact normal never stops, so without this term a bed does not come to rest.
// The reference paper does not state a value; mu_r = 0.05 is the LIGGGHTS benchmark's.
//
// Optional cohesion, simplified JKR (as LIGGGHTS `cohesion sjkr`): an attraction k_c A with
// A = 2 pi R* delta the geometric overlap area of two spheres of the equivalent radii
// (k_c in J/m^3 = N/m^2). Cohesionless by default.
#include <Eigen/Core>

#include "solver/dem/contact_geometry.hpp"

namespace lpbf::dem {

struct ContactLaw {
  double stiffness_N_per_m = 0;       // k_n
  double damping_ratio = 0;           // zeta
  double friction = 0.4;              // mu (grain-grain and grain-wall)
  double cohesion_J_per_m3 = 0;       // k_c
  double rolling_friction = 0.05;     // mu_r (0 = none)
  bool clamp_tension = true;          // end-of-contact rule (see above)
  double tangential_ratio = 2.0 / 7.0;  // k_t / k_n and gamma_t / gamma_n
};

// zeta for restitution e when the contact ends at zero overlap (no clamp): exact.
double damping_ratio_zero_overlap(double e);
// Restitution of the clamped linear oscillator with damping ratio zeta (closed form).
double restitution_clamped(double zeta);
// zeta giving restitution e under `law.clamp_tension`'s rule.
double damping_ratio_for_restitution(double e, bool clamp_tension);

// Duration of an (unclamped) contact: pi / (omega_0 sqrt(1 - zeta^2)), omega_0 = sqrt(k/m*).
double contact_time(double stiffness_N_per_m, double effective_mass_kg, double damping_ratio);

// The history a contact carries from step to step.
struct ContactHistory {
  Eigen::Vector3d xi = Eigen::Vector3d::Zero();      // tangential spring [m]
  Eigen::Vector3d rolling = Eigen::Vector3d::Zero(); // rolling/twisting spring torque on B [N m]
  double elastic_J = 0;                              // energy in the springs after the update
};

struct ContactLoad {
  Eigen::Vector3d force;      // on B, at the contact point [N]
  Eigen::Vector3d torque;     // pure couple on B from rolling resistance [N m] (A gets minus both)
};

// One contact. `v_rel` is the velocity of B's material point minus A's at the contact point,
// `w_rel` B's angular velocity minus A's. `h` is updated in place (the tangential spring is
// carried over from the previous step and turned into the current tangent plane).
ContactLoad contact_force(const ContactLaw& law, const ContactPoint& cp, const Eigen::Vector3d& v_rel,
                          const Eigen::Vector3d& w_rel, double effective_mass_kg, double effective_radius_m,
                          double dt_s, ContactHistory& h);

}  // namespace lpbf::dem
