#include "solver/sph/kinetics_coupling.hpp"

#include <cmath>

namespace lpbf::sph {

KineticsModule::KineticsModule(core::SimulationState& s)
    : model_(kinetics::make_phase_model(s.scene.at("kinetics").at("model").get<std::string>(),
                                        kinetics::params_from_scene(s.scene))),
      initial_(s.scene.at("kinetics").at("initial").get<std::string>()),
      dT_K_(s.scene.at("numerics").at("kinetics_dT_K").get<double>()),
      max_steps_(s.scene.at("numerics").at("kinetics_max_steps").get<long long>()) {
  auto& p = s.particles;
  state_.resize(p.n, kinetics::initial_from_string(initial_));
  T_last_K_.assign(p.T_K.begin(), p.T_K.end());
  last_step_.assign(p.n, 0);
  step_time_s_.assign(static_cast<std::size_t>(max_steps_) + 1, 0.0);
  due_.resize(p.n);
  bucket_start_.assign(static_cast<std::size_t>(max_steps_) + 2, 0);
  cursor_.assign(static_cast<std::size_t>(max_steps_) + 1, 0);
  // Per-particle arrays of the module, registered so a re-sort moves them and tests can see them.
  const std::size_t d = p.n * sizeof(double);
  auto& reg = p.registry;
  const auto add = [&](const char* name, std::vector<double>& v) {
    reg.record(name, "kinetics", d, [&v](const auto& o) { core::permute_vector(v, o); });
  };
  add("kinetics.beta", state_.beta);
  add("kinetics.alpha_gb", state_.alpha_gb);
  add("kinetics.alpha_wid", state_.alpha_wid);
  add("kinetics.alpha_ms", state_.alpha_ms);
  add("kinetics.alpha_ms_at_decomp_start", state_.alpha_ms_at_decomp_start);
  add("kinetics.cooling_rate_K_per_s", state_.cooling_rate_K_per_s);
  add("kinetics.T_last_K", T_last_K_);
  reg.record("kinetics.last_step", "kinetics", p.n * sizeof(std::uint32_t),
             [this](const auto& o) { core::permute_vector(last_step_, o); });
  s.phases = {state_.beta.data(), state_.alpha_ms.data(), state_.alpha_wid.data(), state_.alpha_gb.data()};
}

void KineticsModule::advance(core::SimulationState& s, bool all_members) {
  const std::uint32_t* rows = s.active.rows();
  const std::size_t n = s.active.size();
  const double* T = s.particles.T_K.data();
  const auto M = static_cast<std::uint32_t>(max_steps_);
  // Bucket b = steps since the particle's last advance (1..M); 0 = not due.
  const double* T_prev = s.particles.T_prev_K.data();
  // A particle that joined the active set since the last scan has not been advanced while it sat
  // at T_initial outside it (the set does not step cold particles): it starts from its state
  // before this step.
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t a = rows[i];
    if (step_ - last_step_[a] > M) {
      last_step_[a] = step_ - 1;
      T_last_K_[a] = T_prev[a];
    }
  }
  auto bucket_of = [&](std::uint32_t a) -> std::uint32_t {
    const std::uint32_t age = step_ - last_step_[a];
    if (age == 0) return 0;
    if (all_members || age >= M || std::abs(T[a] - T_last_K_[a]) >= dT_K_) return std::min(age, M);
    return 0;
  };
  std::fill(bucket_start_.begin(), bucket_start_.end(), 0u);
  for (std::size_t i = 0; i < n; ++i) ++bucket_start_[bucket_of(rows[i]) + 1];
  for (std::size_t b = 1; b < bucket_start_.size(); ++b) bucket_start_[b] += bucket_start_[b - 1];
  std::uint32_t* out = due_.data();
  std::vector<std::uint32_t>& cursor = cursor_;
  std::copy(bucket_start_.begin(), bucket_start_.end() - 1, cursor.begin());
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t a = rows[i];
    const std::uint32_t b = bucket_of(a);
    if (b) out[cursor[b]++] = a;
  }
  for (std::uint32_t b = 1; b <= M; ++b) {
    const std::uint32_t begin = bucket_start_[b], end = bucket_start_[b + 1];
    if (begin == end) continue;
    // Everyone in bucket b was last advanced at step step_ - b.
    const double t_last = step_time_s_[(step_ - b) % (M + 1)];
    const double elapsed = t_now_s_ - t_last;
    if (!(elapsed > 0.0)) continue;
    model_->update(state_, T_last_K_.data(), T, elapsed, out + begin, end - begin);
    ++calls_;
    particle_advances_ += end - begin;
    for (std::uint32_t k = begin; k < end; ++k) {
      T_last_K_[out[k]] = T[out[k]];
      last_step_[out[k]] = step_;
    }
  }
}

void KineticsModule::after_update(core::SimulationState& s) {
  ++step_;
  t_now_s_ = s.t_s + s.dt_s;
  step_time_s_[step_ % (static_cast<std::size_t>(max_steps_) + 1)] = t_now_s_;
  advance(s, dT_K_ <= 0.0);
}

void KineticsModule::synchronise(core::SimulationState& s) {
  if (step_ > 0) advance(s, true);
}

nlohmann::json KineticsModule::report() const {
  return {{"model", std::string(model_->name())},
          {"initial", initial_},
          {"event_dT_K", dT_K_},
          {"max_steps_between_advances", max_steps_},
          {"batch_calls", calls_},
          {"particle_advances", particle_advances_}};
}

std::unique_ptr<core::Module> make_kinetics(core::SimulationState& s) { return std::make_unique<KineticsModule>(s); }

core::ModuleSpec kinetics_module() {
  core::ModuleSpec m{"kinetics",
                     "Ti-6Al-4V phase fractions from each particle's temperature history",
                     {core::Field::temperature, core::Field::temperature_prev},
                     {"conduction"},
                     true,
                     "",
                     false,
                     &make_kinetics};
  using K = core::KeyType;
  using nlohmann::json;
  m.parameters = {
      {"numerics.density_diffusion",
       {
          {"numerics.kinetics_dT_K", K::Number, 1.0, 0.0, 5.0, false, {}, 0, "advance a particle's phase model when its T moved this much since the last advance [K] (0: every step)"},
          {"numerics.kinetics_max_steps", K::Integer, 64, 1.0, 4096.0, false, {}, 0, "... or after this many thermal steps"},
       }},
      {"physics.enable",
       {
          {"kinetics.model", K::String, "murgau", {}, {}, false, {"murgau", "nitzler"}, 0, "phase model"},
          {"kinetics.initial", K::String, "alpha_ms", {}, {}, false, {"alpha_ms", "beta"}, 0, "starting microstructure"},
          {"kinetics.equilibrium", K::String, "murgau", {}, {}, false, {"murgau", "kelly", "nitzler"}, 0, "equilibrium alpha(T) of the murgau model (physics.md 1.2)"},
          {"kinetics.beta_transus_K", K::Number, 1268.0, 0.0, 1e4, true, {}, 0, "beta transus: upper end of the alpha kinetics [K]"},
          {"kinetics.Ms_K", K::Number, 848.15, 0.0, 1e4, true, {}, 0, "martensite start temperature [K]"},
          {"kinetics.km_b_per_K", K::Number, 0.005, 0.0, 1.0, false, {}, 0, "Koistinen-Marburger coefficient b (murgau) [1/K]"},
          {"kinetics.martensite_full_rate_K_per_s", K::Number, 410.0, 0.0, 1e12, false, {}, 0, "cooling rate above which all beta may become alpha' [K/s]"},
          {"kinetics.martensite_partial_rate_K_per_s", K::Number, 20.0, 0.0, 1e12, false, {}, 0, "cooling rate above which beta beyond equilibrium becomes alpha' [K/s]"},
          {"kinetics.alpha_split", K::String, "sequential", {}, {}, false, {"sequential", "parallel"}, 0, "alpha_gb then alpha_wid with clamp, or both from the old state (physics.md 1.4)"},
          {"kinetics.decomposition_time_unit", K::String, "minutes", {}, {}, false, {"minutes", "seconds"}, 0, "time unit of the alpha' decomposition JMAK table (physics.md 1.6)"},
          {"kinetics.above_transus", K::String, "dissolve", {}, {}, false, {"dissolve", "decay", "reset"}, 0, "murgau at/above beta_transus_K: alpha' (first), alpha_wid, alpha_gb go to beta by the Kelly-Kampe parabolic law, t_crit 0.53 s at 1300 K (dissolve); alpha' only by its tempering JMAK table (decay); pure beta at once (reset) (physics.md 1.6)"},
          {"kinetics.substep_max_K", K::Number, 5.0, 0.0, 100.0, true, {}, 0, "largest temperature change per internal kinetics sub-step [K]"},
          {"kinetics.rate_smoothing_K", K::Number, 10.0, 0.0, 1000.0, false, {}, 0, "temperature window smoothing the cooling rate of the martensite gates [K]"},
       }},
  };
  // kinetics::PhaseState per particle: 4 fractions, X_m0, cooling rate.
  m.memory = [](const core::RunConfig&, bool) { return core::ModuleMemory{6 * sizeof(double), 0}; };
  return m;
}

}  // namespace lpbf::sph
