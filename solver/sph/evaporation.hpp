#pragma once
// The `evaporation` module: Hertz-Knudsen evaporative loss of the chamber-facing surface on a
// fixed geometry (the thermal rungs), q = 0.82 L_v p_sat(T) sqrt(M / (2 pi R T)) per area with
// Clausius-Clapeyron p_sat (physics.md 5). `recoil` applies the same law (EvaporationLaw) on the
// moving melt surface. With an evaporating module the enthalpy cap only guards (1.5 T_b unless
// material.temperature_cap_K is set); the steps it still acts on are counted as a warning.
#include <cstddef>
#include <memory>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "solver/core/module.hpp"

namespace lpbf::sph {

inline constexpr double kGasConstant = 8.314462618;   // J/(mol K)

struct EvaporationLaw {
  double boiling_K = 3100.0;
  double vaporisation_heat_J_per_kg = 8.84e6;
  double molar_mass_kg_per_mol = 0.0479;
  double ambient_pressure_Pa = 101325.0;

  static EvaporationLaw from_scene(const nlohmann::json& resolved_scene);
  double saturation_pressure_Pa(double T_K) const;
  double evaporation_flux_W_per_m2(double T_K) const;
  double evaporation_flux_slope(double T_K) const;   // d q_evap / dT [W/(m^2 K)]
};

class EvaporationModule final : public core::Module {
 public:
  explicit EvaporationModule(core::SimulationState& s);
  double stable_dt_s(const core::SimulationState&) const override { return dt_bound_s_; }
  void add_power(core::SimulationState& s) override;
  void after_update(core::SimulationState& s) override;
  nlohmann::json report() const override;

 private:
  EvaporationLaw law_;
  std::vector<std::uint32_t> particle_;   // chamber-facing surface particles
  std::vector<double> area_m2_;
  std::vector<double> c_min_;             // m c_p,min of each (the step bound's heat capacity)
  double dt_bound_s_;
  double evaporated_J_ = 0.0, max_power_W_ = 0.0, max_T_K_ = 0.0;
  std::size_t cap_hits_ = 0, capped_steps_ = 0;
};

std::unique_ptr<core::Module> make_evaporation(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec evaporation_module();

}  // namespace lpbf::sph
