#pragma once
// The `kinetics` module: the Ti-6Al-4V phase model (solver/kinetics) at every active particle,
// driven by the particle's temperature history (physics.md 1.8).
//
// Event-driven coupling: the model integrates a step with T linear in time and sub-steps it
// itself by at most Params::substep_max_K (5 K), so calling it every thermal step (0.1-1 us) for
// a particle whose temperature barely moves only repeats work. A particle is advanced when its
// temperature has moved by numerics.kinetics_dT_K (1 K, well inside the model's own 5 K
// sub-step) since its last advance, or numerics.kinetics_max_steps thermal steps have passed;
// the call covers exactly the elapsed time, from the temperature at the last advance to the
// current one. Particles due at the same elapsed time go in one batch call (at most
// kinetics_max_steps calls per step, one virtual call each). With kinetics_dT_K = 0 every active
// particle is advanced every step. Everything is brought up to date before snapshots and the
// summary (synchronise). Fractions are published as SimulationState::phases.
#include <memory>

#include "solver/core/module.hpp"
#include "solver/kinetics/kinetics.hpp"

namespace lpbf::sph {

class KineticsModule final : public core::Module {
 public:
  explicit KineticsModule(core::SimulationState& s);
  void after_update(core::SimulationState& s) override;
  void synchronise(core::SimulationState& s) override;
  nlohmann::json report() const override;
  const kinetics::PhaseState& phases() const { return state_; }

 private:
  // Advance the listed particles: bucket them by the step of their last advance, one call per bucket.
  void advance(core::SimulationState& s, bool all_members);

  std::unique_ptr<kinetics::PhaseModel> model_;
  kinetics::PhaseState state_;
  std::string initial_;
  double dT_K_;
  long long max_steps_;
  std::vector<double> T_last_K_;           // temperature at the particle's last advance
  std::vector<std::uint32_t> last_step_;   // thermal step of the last advance
  std::vector<double> step_time_s_;        // ring: time at the end of step k (k mod max_steps + 1)
  std::vector<std::uint32_t> due_, bucket_start_, cursor_;
  std::uint32_t step_ = 0;
  double t_now_s_ = 0.0;
  std::size_t calls_ = 0, particle_advances_ = 0;
};

std::unique_ptr<core::Module> make_kinetics(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec kinetics_module();

}  // namespace lpbf::sph
