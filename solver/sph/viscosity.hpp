#pragma once
// Dynamic viscosity of the melt (physics.md 3.5, 3.6; reference paper 2.2.2).
//
// Liquid (T >= T_l): Arrhenius law through two anchors,
//   mu(T) = mu_0 exp(E_R / T),  E_R = ln(mu_1/mu_2) / (1/T_1 - 1/T_2),  mu_0 = mu_1 exp(-E_R/T_1),
// with (T_1, mu_1) = (material.liquidus_K, material.viscosity_at_liquidus_Pa_s = 3.3 mPa s) and
// (T_2, mu_2) = (material.viscosity_high_T_K = 3100 K, material.viscosity_at_high_T_Pa_s = 0.61 mPa s):
// E_R = 8668.6 K, mu_0 = 3.723e-5 Pa s for the defaults. Above T_2 the law is extrapolated.
//
// Mushy zone (T_s < T < T_l): the solid fraction f_s = 1 - f_l stiffens the melt like a
// suspension (Krieger & Dougherty 1959, physics.md 3.6 option 4),
//   mu = mu_l(T) (1 - f_s / 0.6)^(-2.5 * 0.6),
// and, as in the reference paper, the result is capped at material.mushy_viscosity_cap_Pa_s
// (10 mPa s): the explicit viscous step bound 0.125 h^2 rho / mu would otherwise vanish as
// f_s -> 0.6. With the defaults the cap is reached at f_s = 0.314, so most of the mushy interval
// flows at 10 mPa s. (Carman-Kozeny drag is the alternative physics.md names; it is not used.)
//
// material.viscosity_Pa_s pins one constant for every liquid and mushy particle (tests).
#include <nlohmann/json_fwd.hpp>

namespace lpbf::sph {

struct ViscositySpec {
  double liquidus_K = 1933.0;
  double at_liquidus_Pa_s = 3.3e-3;
  double high_T_K = 3100.0;
  double at_high_T_Pa_s = 0.61e-3;
  double mushy_cap_Pa_s = 10e-3;
  double pinned_Pa_s = 0.0;   // > 0: constant viscosity

  // material.* keys of a resolved scene; throws lpbf::Error naming the key for bad anchors.
  static ViscositySpec from_scene(const nlohmann::json& resolved_scene);
};

class Viscosity {
 public:
  explicit Viscosity(const ViscositySpec& spec);

  double activation_K() const { return E_R_; }   // E / R
  double prefactor_Pa_s() const { return mu0_; }
  // Liquid law (no cap), any T > 0.
  double liquid_Pa_s(double T_K) const;
  // Liquid or mushy particle at temperature T with liquid fraction f_l in (0, 1].
  double of(double T_K, double liquid_fraction) const;
  // The largest value of() can return (bounds the viscous time step).
  double max_Pa_s() const;

 private:
  ViscositySpec spec_;
  double E_R_ = 0.0, mu0_ = 0.0;
};

}  // namespace lpbf::sph
