#pragma once
// The `recoil` module: vapour recoil pressure on the liquid surface and the evaporative heat
// loss that goes with it (physics.md 5; Anisimov 1968, Knight 1979).
//   p_sat(T)   = p_atm exp(L_v M (T - T_b) / (R T T_b))               (Clausius-Clapeyron)
//   p_recoil   = 0.54 p_sat(T)
//   q_evap     = 0.82 L_v p_sat(T) sqrt(M / (2 pi R T))   [W/m^2]   (Hertz-Knudsen, 18 % back-flux)
// with T_b = material.boiling_K, L_v = material.vaporisation_heat_J_per_kg,
// M = material.molar_mass_kg_per_mol, p_atm = domain.ambient_pressure_Pa.
//
// Surface, normal and area from the colour-function gradient (physics.md 6, option 3) of every
// flowing particle over all its metal neighbours (melt_flow's region, wcsph.hpp):
//   grad c_a = s_G sum_b V_b grad_a W_ab,   n_a = -grad c_a / |grad c_a| (outward),
//   A_a = 2 V_a |grad c_a|.
// Without gas particles the metal's colour function only falls from 1 to 1/2 over the particles
// (the other half of the jump lies beyond the last particle layer), hence the 2: on a lattice it
// is exact, the A_a of a flat surface's top layers sum to its area to round-off (the half-space
// pair sum is half the first lattice moment that s_G normalises). Surface particles are those
// with |grad c_a| h >= kSurfaceGradientThreshold (0.02: the second layer below a flat surface has
// 0.035, the first 0.60; disorder noise in the bulk stays below it).
//
// At the end of each thermal step (after melt_flow has moved the melt and published its colour
// gradient) the surface, forces, evaporation and the time-step bounds are evaluated for the state
// the next step starts from, so the step that applies them is chosen with their bounds (a surface
// that jumps past T_b in one step is stepped at its own bound at once, not one step late). In the
// source stage of that step a surface particle a receives
//   F_a = -p_recoil(T_a) A_a n_a = 2 p_recoil(T_a) V_a grad c_a      (into the melt)
// through the force field, which melt_flow holds over its sub-steps, and loses the power
// q_evap(T_a) A_a, booked as energy.evaporated_J (with the boiling cap's excess). Stable step:
// the linearised evaporative cooling of a surface particle, dt <= m c_p / (2 A dq/dT), and the
// held force: F/m alone moves a particle at most p/10 in a thermal step, dt <= sqrt(0.2 p m / |F|)
// (the force is evaluated once per thermal step; a particle it has pushed into the melt must not
// go on feeling it).
// Needs melt_flow (its region and neighbour pairs); without liquid it does nothing.
#include <cstddef>
#include <memory>
#include <vector>

#include "solver/core/module.hpp"
#include "solver/sph/wcsph.hpp"

namespace lpbf::sph {

inline constexpr double kGasConstant = 8.314462618;        // J/(mol K)
inline constexpr double kSurfaceGradientThreshold = 0.02;   // |grad c| h
inline constexpr double kHeldForceTravel = 0.2;             // 2 x (p/10): dt <= sqrt(0.2 p m / |F|)

struct RecoilLaw {
  double boiling_K = 3100.0;
  double vaporisation_heat_J_per_kg = 8.84e6;
  double molar_mass_kg_per_mol = 0.0479;
  double ambient_pressure_Pa = 101325.0;

  static RecoilLaw from_scene(const nlohmann::json& resolved_scene);
  double saturation_pressure_Pa(double T_K) const;
  double recoil_pressure_Pa(double T_K) const { return 0.54 * saturation_pressure_Pa(T_K); }
  double evaporation_flux_W_per_m2(double T_K) const;
  double evaporation_flux_slope(double T_K) const;   // d q_evap / dT [W/(m^2 K)]
};

// Recoil of one thermal step on the fluid rows of a flow block, row by row.
struct RecoilRows {
  std::vector<double> gx, gy, gz;      // colour gradient [1/m] (when computed here)
  std::vector<double> fx_N, fy_N, fz_N;
  std::vector<double> area_m2, evaporation_W;   // 0 off the surface
};
struct RecoilTotals {
  double force_N[3] = {0.0, 0.0, 0.0};
  double area_m2 = 0.0, evaporation_W = 0.0, max_pressure_Pa = 0.0;
  std::size_t surface = 0;
};
// T_K_row[a]: temperature of fluid row a; rows with skip[a] != 0 (not flowing any more) get nothing.
// The colour gradient is computed here (tests) or taken from the region (the module).
RecoilTotals recoil_on_surface(const RecoilLaw& law, const FlowConstants& c, const Periodicity& per,
                               const neighbors::PairList& pairs, const FlowBlock& b, const double* T_K_row,
                               const std::uint8_t* skip, RecoilRows& out);
RecoilTotals recoil_on_surface(const RecoilLaw& law, const FlowConstants& c, const FlowBlock& b,
                               const double* gx, const double* gy, const double* gz, const double* T_K_row,
                               const std::uint8_t* skip, RecoilRows& out);

class RecoilModule final : public core::Module {
 public:
  explicit RecoilModule(core::SimulationState& s);
  double stable_dt_s(const core::SimulationState& s) const override;
  void add_power(core::SimulationState& s) override;
  void after_update(core::SimulationState& s) override;
  nlohmann::json report() const override;
  const RecoilLaw& law() const { return law_; }

 private:
  RecoilLaw law_;
  RecoilRows rows_;
  std::vector<double> T_row_;
  RecoilTotals pending_;   // what after_update evaluated for the next step
  double dt_bound_s_;
  double impulse_N_s_[3] = {0.0, 0.0, 0.0};
  double max_pressure_Pa_ = 0.0, evaporated_J_ = 0.0, max_area_m2_ = 0.0, max_T_K_ = 0.0;
  std::size_t max_surface_particles_ = 0, steps_ = 0;
};

std::unique_ptr<core::Module> make_recoil(core::SimulationState& s);

}  // namespace lpbf::sph
