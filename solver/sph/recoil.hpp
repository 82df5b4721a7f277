#pragma once
// The `recoil` module: vapour recoil pressure on the liquid surface and the evaporative heat loss
// that goes with it (physics.md 5; Anisimov 1968, Knight 1979), on the surface particles found
// from melt_flow's colour gradient, evaluated at the end of a thermal step for the next one.
// Needs melt_flow; without liquid it does nothing. Laws, surface area and step bounds:
// docs/solver-internals.md.
#include <cstddef>
#include <memory>
#include <vector>

#include "solver/core/module.hpp"
#include "solver/sph/evaporation.hpp"
#include "solver/sph/wcsph.hpp"

namespace lpbf::sph {

inline constexpr double kSurfaceGradientThreshold = 0.02;   // |grad c| h
inline constexpr double kHeldForceTravel = 0.2;             // 2 x (p/10): dt <= sqrt(0.2 p m / |F|)

// The evaporation module's Hertz-Knudsen law plus the recoil pressure of the same vapour.
struct RecoilLaw : EvaporationLaw {
  static RecoilLaw from_scene(const nlohmann::json& resolved_scene) { return {EvaporationLaw::from_scene(resolved_scene)}; }
  double recoil_pressure_Pa(double T_K) const { return 0.54 * saturation_pressure_Pa(T_K); }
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

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec recoil_module();

}  // namespace lpbf::sph
