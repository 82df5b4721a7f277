#include "solver/sph/kinetics_coupling.hpp"

namespace lpbf::sph {

KineticsModule::KineticsModule(core::SimulationState& s)
    : model_(kinetics::make_phase_model(s.scene.at("kinetics").at("model").get<std::string>(),
                                        kinetics::params_from_scene(s.scene))),
      initial_(s.scene.at("kinetics").at("initial").get<std::string>()) {
  auto& p = s.particles;
  state_.resize(p.n, kinetics::initial_from_string(initial_));
  // Per-particle arrays of the model, registered so a re-sort moves them and tests can see them.
  const std::size_t d = p.n * sizeof(double);
  auto& reg = p.registry;
  reg.record("kinetics.beta", "kinetics", d, [this](const auto& o) { core::permute_vector(state_.beta, o); });
  reg.record("kinetics.alpha_gb", "kinetics", d, [this](const auto& o) { core::permute_vector(state_.alpha_gb, o); });
  reg.record("kinetics.alpha_wid", "kinetics", d, [this](const auto& o) { core::permute_vector(state_.alpha_wid, o); });
  reg.record("kinetics.alpha_ms", "kinetics", d, [this](const auto& o) { core::permute_vector(state_.alpha_ms, o); });
  reg.record("kinetics.alpha_ms_at_decomp_start", "kinetics", d,
             [this](const auto& o) { core::permute_vector(state_.alpha_ms_at_decomp_start, o); });
  reg.record("kinetics.cooling_rate_K_per_s", "kinetics", d,
             [this](const auto& o) { core::permute_vector(state_.cooling_rate_K_per_s, o); });
  s.phases = {state_.beta.data(), state_.alpha_ms.data(), state_.alpha_wid.data(), state_.alpha_gb.data()};
}

void KineticsModule::after_update(core::SimulationState& s) {
  if (s.active.size() == 0) return;
  model_->update(state_, s.particles.T_prev_K.data(), s.particles.T_K.data(), s.dt_s, s.active.rows(), s.active.size());
}

nlohmann::json KineticsModule::report() const {
  return {{"model", std::string(model_->name())}, {"initial", initial_}};
}

std::unique_ptr<core::Module> make_kinetics(core::SimulationState& s) { return std::make_unique<KineticsModule>(s); }

}  // namespace lpbf::sph
