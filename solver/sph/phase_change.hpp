#pragma once
// The `phase_change` module: melting and solidification over the mushy zone (physics.md 2.2).
// Enabling it puts the latent heat L into H(T) (released linearly between solidus and
// liquidus; the Simulation builds the Material with latent heat iff this module is enabled) and
// keeps the liquid fraction f_l = clamp((T - T_s) / (T_l - T_s), 0, 1) per particle. Without
// it, H(T) carries no latent heat and no liquid-fraction field exists.
#include <memory>

#include "solver/core/module.hpp"

namespace lpbf::sph {

class PhaseChangeModule final : public core::Module {
 public:
  explicit PhaseChangeModule(core::SimulationState& s);
  void after_update(core::SimulationState& s) override;
  nlohmann::json report() const override;

 private:
  double max_liquid_fraction_seen_ = 0.0;
};

std::unique_ptr<core::Module> make_phase_change(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec phase_change_module();

}  // namespace lpbf::sph
