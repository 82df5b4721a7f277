#pragma once
// Ti-6Al-4V thermophysical properties (physics.md section 4) and the enthalpy formulation with a
// mushy zone (physics.md 2.2). Every property may be pinned to a constant by the scene
// (material.conductivity_W_per_mK etc., null = temperature dependent).
//
// Property fits (T in K, Mills 2002 via Fan & Liou 2012, physics.md table 4):
//   solid alpha+beta (T < 1268 K): k = 1.2595 + 0.0157 T,  c_p = 483.04 + 0.215 T
//   solid beta (1268 K <= T < T_s): k = 3.5127 + 0.0127 T,  c_p = 412.7 + 0.1801 T
//   liquid (T >= T_l):              k = -12.752 + 0.024 T,   c_p = 831
//   rho = 4420 - 0.154 (T - 298) (solid), 3920 - 0.68 (T - T_l) (liquid)
// Mushy zone (T_s < T < T_l): k and rho blend linearly in the liquid fraction between the solid
// fit at T and the liquid fit at T; c_p is the constant c_m = (c_s(T_s) + c_l) / 2 so that H is
// piecewise linear there, as physics.md 2.2 prescribes, and latent heat L is released linearly
// in T. Without the phase_change module the same H(T) holds with L = 0.
//
// H(T) is the integral of c_p from 298 K (H(298 K) = 0); c_p is piecewise linear, so H is
// piecewise quadratic and its inversion T(H) is closed form on each branch (the exact Newton
// limit, no table needed): with u = T - T0, H - H0 = c0 u + b u^2 / 2.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace lpbf::core {

namespace ti64 {  // preset fits, physics.md table 4 (T in K)
inline constexpr double kTref = 298.0;  // H(kTref) = 0; reference of the solid density fit
inline double cp_alpha_beta(double T) { return 483.04 + 0.215 * T; }
inline double cp_beta(double T) { return 412.7 + 0.1801 * T; }
inline constexpr double kCpLiquid = 831.0;
inline double k_alpha_beta(double T) { return 1.2595 + 0.0157 * T; }
inline double k_beta(double T) { return 3.5127 + 0.0127 * T; }
inline double k_liquid(double T) { return -12.752 + 0.024 * T; }
inline double rho_solid(double T) { return 4420.0 - 0.154 * (T - kTref); }
inline double rho_liquid(double T, double T_l) { return 3920.0 - 0.68 * (T - T_l); }
}  // namespace ti64

struct MaterialSpec {
  std::string preset = "Ti-6Al-4V";
  std::optional<double> conductivity_W_per_mK, density_kg_per_m3, specific_heat_J_per_kgK;  // pinned values
  double latent_heat_J_per_kg = 286e3;
  double solidus_K = 1878.0;
  double liquidus_K = 1933.0;
  double boiling_K = 3100.0;
  // Enthalpy cap (enthalpy_update.hpp): material.temperature_cap_K, or boiling_K when unset
  // without an evaporating module (recoil, evaporation: ModuleSpec::evaporates), 1.5 boiling_K
  // with one (its Hertz-Knudsen loss limits the surface temperature; the cap only catches an overshoot).
  double temperature_cap_K = 3100.0;
  double absorptivity = 0.35;
  double emissivity = 0.32;
  double beta_transus_K = 1268.0;   // where the solid property fits switch branch

  // material.* keys of a resolved scene.
  static MaterialSpec from_scene(const nlohmann::json& resolved_scene);
  // All properties pinned (analytic tests).
  static MaterialSpec constant(double k, double rho, double cp, double latent, double solidus, double liquidus);
};

class Material {
 public:
  // latent_heat = false: the phase_change module is off, H(T) carries no latent heat.
  Material(const MaterialSpec& spec, bool latent_heat);

  const MaterialSpec& spec() const { return spec_; }
  bool latent_heat() const { return latent_; }
  double solidus_K() const { return spec_.solidus_K; }
  double liquidus_K() const { return spec_.liquidus_K; }
  double boiling_K() const { return spec_.boiling_K; }

  double liquid_fraction(double T) const {
    return std::clamp((T - spec_.solidus_K) / (spec_.liquidus_K - spec_.solidus_K), 0.0, 1.0);
  }
  // True specific heat (latent heat excluded) [J/(kg K)]. Inline: called per particle per step.
  double cp(double T) const {
    if (pin_cp_) return cp_pinned_;
    if (T >= spec_.liquidus_K) return ti64::kCpLiquid;
    if (T > spec_.solidus_K) return c_mushy_;
    return T < spec_.beta_transus_K ? ti64::cp_alpha_beta(T) : ti64::cp_beta(T);
  }
  double k(double T) const {
    if (pin_k_) return k_pinned_;
    const auto solid = [&](double t) { return t < spec_.beta_transus_K ? ti64::k_alpha_beta(t) : ti64::k_beta(t); };
    if (T >= spec_.liquidus_K) return ti64::k_liquid(T);
    if (T <= spec_.solidus_K) return solid(T);
    const double f = liquid_fraction(T);
    return (1.0 - f) * solid(T) + f * ti64::k_liquid(T);
  }
  double rho(double T) const {
    if (pin_rho_) return rho_pinned_;
    const double Tl = spec_.liquidus_K;
    if (T >= Tl) return ti64::rho_liquid(T, Tl);
    if (T <= spec_.solidus_K) return ti64::rho_solid(T);
    const double f = liquid_fraction(T);
    return (1.0 - f) * ti64::rho_solid(T) + f * ti64::rho_liquid(T, Tl);
  }
  // Specific enthalpy [J/kg] and its inverse.
  double H(double T) const;
  double T_of_H(double H) const {
    std::size_t i = 0;
    while (i + 1 < nseg_ && H >= seg_[i + 1].H0) ++i;
    const Segment& s = seg_[i];
    const double dH = H - s.H0;
    const double disc = std::max(s.c0 * s.c0 + 2.0 * s.b * dH, 0.0);
    return s.T0 + 2.0 * dH / (s.c0 + std::sqrt(disc));
  }
  // The enthalpy cap: H(spec().temperature_cap_K), and the temperature it stands for.
  double H_cap() const { return H_cap_; }
  double cap_K() const { return spec_.temperature_cap_K; }
  // Smallest rho c_p / k over [T_lo, T_hi] (sampled every 1 K and at the branch points):
  // the conduction time-step bound's material factor (physics.md 2.3, true c_p).
  double min_rhoc_over_k(double T_lo, double T_hi) const;

 private:
  // c_p,eff(T) = c0 + b (T - T0) on [T0, next T0), latent rate included; H(T0) = H0.
  struct Segment {
    double T0, H0, c0, b;
  };
  MaterialSpec spec_;
  bool latent_;
  std::array<Segment, 4> seg_{};
  std::size_t nseg_ = 0;
  double c_mushy_ = 0.0;
  bool pin_k_ = false, pin_rho_ = false, pin_cp_ = false;
  double k_pinned_ = 0.0, rho_pinned_ = 0.0, cp_pinned_ = 0.0;
  double H_cap_ = 0.0;
};

}  // namespace lpbf::core
