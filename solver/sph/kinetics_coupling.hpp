#pragma once
// The `kinetics` module: the Ti-6Al-4V phase model (solver/kinetics) at every active particle,
// every step, from the particle's temperature at both ends of the step (T_prev_K -> T_K over dt;
// the model sub-steps and keeps its own smoothed cooling rate). One batch call per step over the
// active set; particles outside it are at T_initial and stay in their initial state.
// Publishes the four fractions for summaries and snapshots (SimulationState::phases).
#include <memory>

#include "solver/core/module.hpp"
#include "solver/kinetics/kinetics.hpp"

namespace lpbf::sph {

class KineticsModule final : public core::Module {
 public:
  explicit KineticsModule(core::SimulationState& s);
  void after_update(core::SimulationState& s) override;
  nlohmann::json report() const override;
  const kinetics::PhaseState& phases() const { return state_; }

 private:
  std::unique_ptr<kinetics::PhaseModel> model_;
  kinetics::PhaseState state_;
  std::string initial_;
};

std::unique_ptr<core::Module> make_kinetics(core::SimulationState& s);

}  // namespace lpbf::sph
