#include "solver/run/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "lpbf_version.hpp"
#include "solver/core/enthalpy_update.hpp"
#include "solver/base/error.hpp"
#include "solver/run/geometry.hpp"
#include "solver/io/scene.hpp"
#include "solver/base/sha256.hpp"
#include "solver/io/snapshot_writer.hpp"
#include "solver/laser/scan_path.hpp"
#include "solver/metrics/summary.hpp"
#include "solver/metrics/thermal_history.hpp"
#include "solver/core/kernels.hpp"

namespace lpbf::core {

using clock = std::chrono::steady_clock;

template <class F>
void Simulation::timed(const std::string& key, F&& f) {
  const auto t0 = clock::now();
  f();
  seconds_[key] += std::chrono::duration<double>(clock::now() - t0).count();
}

Simulation::Simulation(nlohmann::json scene, const std::filesystem::path& base_dir)
    : state_(std::make_unique<SimulationState>()), start_(clock::now()) {
  auto& s = *state_;
  s.scene = std::move(scene);
  resolve_plate_grading(s.scene);
  s.config = RunConfig::from_scene(s.scene);
  const auto specs = resolve_modules(s.scene.at("physics").at("enable").get<std::vector<std::string>>(), s.scene,
                                     &auto_note_);
  for (const auto* m : specs) {
    if (m->solve_case)   // e.g. ["analytic"]: no particles, no time loop (lpbf solve runs it directly)
      throw Error(fmt::format("scene: physics.enable = [\"{}\"] is a whole-case model; it has no particle time loop",
                              m->name));
    if (m->user_selectable) s.enabled.emplace_back(m->name);
  }
  s.material = std::make_unique<Material>(MaterialSpec::from_scene(s.scene), s.is_enabled("phase_change"));
  const auto path = laser::ScanPath::from_scene(s.scene);
  s.t_end_s = path.total_s();
  moving_geometry_ = geometry_moves(s);
  require_frozen_geometry_for_grading(s);   // before a bed is rained for nothing

  timed("setup.geometry", [&] {
    const auto g = build_particles(s.scene, s.config, *s.material, base_dir, s.particles);
    s.box = g.box;
    s.z_surface_m = g.z_surface_m;
    s.z_bottom_m = g.z_bottom_m;
    if (!s.box.periodic[0]) s.footprint.x_lo = s.box.lo[0], s.footprint.x_hi = s.box.hi[0];
    if (!s.box.periodic[1]) s.footprint.y_lo = s.box.lo[1], s.footprint.y_hi = s.box.hi[1];
    s.footprint.z_lo = s.box.lo[2];
    s.grains = g.grains;
    bed_provenance_ = g.bed_provenance;
  });
  const auto& c = s.config;
  initialise_thermal_state(s.particles, *s.material, c.initial_T_K, "thermal");
  s.min_rhoc_over_k = s.material->rho(c.initial_T_K) * s.material->cp(c.initial_T_K) / s.material->k(c.initial_T_K);
  s.ledger.initial_stored_J = stored_enthalpy_J(s.particles);
  // Modules in table order; conduction publishes the neighbour pairs the active set needs.
  for (const auto* m : specs) {
    timed("setup." + std::string(m->name), [&] { modules_.push_back(m->make(s)); });
    built_.emplace_back(m->name);
    for (Field f : m->fields)
      if (!s.particles.has(f)) s.particles.require(f, m->name);
  }
  if (c.active_set && s.neighbours) {
    s.active.reset_tracking(s.particles.n, s.neighbours, c.initial_T_K, c.active_threshold_K);
    for (auto& m : modules_) m->seed_active(s);
    for (std::size_t i = 0; i < s.particles.n; ++i)   // a body that does not start uniform
      if (std::abs(s.particles.T_K[i] - c.initial_T_K) > c.active_threshold_K) s.active.activate(std::uint32_t(i));
  } else {
    s.active.reset_all(s.particles.n);
  }
  metrics::ThermalThresholds th;
  th.solidus_K = s.material->solidus_K();
  th.beta_transus_K = s.material->spec().beta_transus_K;
  // Crossing times interpolated in H (thermal_history.hpp): a step across the solidus does not
  // bias the cooling rates.
  const auto* material = s.material.get();
  if (s.particles.has(Field::enthalpy))
    history_ = std::make_unique<metrics::ThermalHistory>(
        s.particles.n, th, s.particles.T_K.data(), [material](double T) { return material->H(T); },
        s.particles.H_J_per_kg.data(), 0.0);
  else
    history_ = std::make_unique<metrics::ThermalHistory>(s.particles.n, th, s.particles.T_K.data(), 0.0);
  s.particles.registry.record("metrics.thermal_history", "metrics",
                              s.particles.n * (history_->interpolates_in_enthalpy() ? 10 : 9) * sizeof(double));
  if (moving_geometry_) {
    history_->track_melt_sites();
    s.particles.registry.record("metrics.melt_sites", "metrics", s.particles.n * 3 * sizeof(double));
  }
  pool_length_ = std::make_unique<metrics::PoolLengthTracker>(s.material->solidus_K(), s.footprint, s.z_surface_m);
  if (!s.neighbours) {
    own_pairs_ = std::make_unique<neighbors::PairList>();
    neighbors::CellGrid grid;
    const neighbors::Positions pos{s.particles.x_m.data(), s.particles.y_m.data(), s.particles.z_m.data(), s.particles.n};
    neighbors::build_pairs(pos, sph::kKernelSupport * c.h_m(), s.box, grid, *own_pairs_);
  }
  if (c.max_steps == 0) refuse_endless_case(path.end_s());
  next_interval_s_ = c.output_interval_s;
  std::sort(s.config.snapshots_s.begin(), s.config.snapshots_s.end());
  setup_wall_s_ = std::chrono::duration<double>(clock::now() - start_).count();
}

Simulation::~Simulation() = default;

metrics::ParticleGeometry Simulation::metric_geometry() const {
  const auto& s = *state_;
  const auto& p = s.particles;
  metrics::NeighbourView v;
  v.pairs = s.neighbours ? s.neighbours : own_pairs_.get();
  v.box = s.box;
  v.radius_m = sph::kKernelSupport * s.config.h_m();
  v.grain = p.grain_id.data();
  // The conduction's contact distance (sph/conduction.cpp: lattice neighbours one contact distance
  // apart are in; a ratio of 0 means the whole support).
  v.contact_m = s.config.contact_distance_ratio > 0.0 ? s.config.contact_distance_ratio * s.config.spacing_m * (1.0 + 1e-9)
                                                      : v.radius_m;
  return {p.x_m.data(), p.y_m.data(), p.z_m.data(), p.volume_m3.data(), p.n, v};
}

void Simulation::refuse_endless_case(double exposure_s) {
  // The bounds the modules report now, with the laser on and after it stops: the run needs at
  // least this many steps (the conduction bound only shrinks as the metal heats).
  auto& s = *state_;
  struct Bound {
    double dt_s = std::numeric_limits<double>::infinity();
    std::string by = "end";
  };
  const auto bound_at = [&](double t_s) {
    const double t_was = s.t_s;
    s.t_s = t_s;
    Bound b;
    for (std::size_t i = 0; i < modules_.size(); ++i)
      if (const double dt = modules_[i]->stable_dt_s(s); dt < b.dt_s) b = {dt, built_[i]};
    s.t_s = t_was;
    return b;
  };
  const Bound on = bound_at(0.0), off = bound_at(exposure_s);
  const double steps = exposure_s / on.dt_s + (s.t_end_s - exposure_s) / off.dt_s;
  if (steps <= kMaxEstimatedSteps) return;
  const Bound& tight = on.dt_s <= off.dt_s ? on : off;
  throw Error(fmt::format(
      "case refused before stepping: it needs at least {:.2g} time steps ({:g} s simulated, steps of at most {:.3g} s "
      "set by {}), over the limit of {:g}. Check numerics.conduction_dt_factor and numerics.laser_step_fraction, "
      "coarsen numerics.spacing_m or shorten laser.cool_down_s, or set numerics.max_steps to run a bounded part",
      steps, s.t_end_s, tight.dt_s, tight.by, kMaxEstimatedSteps));
}

Module* Simulation::module(std::string_view name) const {
  for (std::size_t i = 0; i < built_.size(); ++i)
    if (built_[i] == name) return modules_[i].get();
  return nullptr;
}

bool Simulation::finished() const {
  const auto& s = *state_;
  if (status_ != "ok") return true;
  if (s.config.max_steps > 0 && static_cast<long long>(steps_) >= s.config.max_steps) return true;
  return s.t_s >= s.t_end_s * (1.0 - 1e-12);
}

bool Simulation::step() {
  auto& s = *state_;
  // The step: the tightest module bound, never past the end.
  double dt = std::numeric_limits<double>::infinity();
  std::string limiter = "end";
  for (std::size_t i = 0; i < modules_.size(); ++i) {
    const double b = modules_[i]->stable_dt_s(s);
    if (b < dt) {
      dt = b;
      limiter = built_[i];
    }
  }
  if (s.t_s + dt >= s.t_end_s) {
    dt = s.t_end_s - s.t_s;
    limiter = "end";
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    status_ = "failed";
    reason_ = fmt::format("no finite positive time step at t = {:g} s (limited by {})", s.t_s, limiter);
    if (limiter == "conduction") {
      // Name the particle whose rho c / k set it: which one, where, how hot, whose it is.
      const auto& p = s.particles;
      std::size_t worst = 0;
      double worst_ratio = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < p.n; ++i) {
        const double r = s.material->rho(p.T_K[i]) * s.material->cp(p.T_K[i]) / p.k_W_per_mK[i];
        if (!(r >= worst_ratio)) {
          worst = i;
          worst_ratio = r;
        }
      }
      if (p.n > 0)
        reason_ += fmt::format("; particle {} at ({:.4g}, {:.4g}, {:.4g}) m, T = {:.6g} K, rho c/k = {:.4g} s/m^2, grain {}",
                               worst, p.x_m[worst], p.y_m[worst], p.z_m[worst], p.T_K[worst], worst_ratio, p.grain_id[worst]);
    }
    return false;
  }
  s.dt_s = dt;
  ++dt_limited_by_[limiter];
  for (std::size_t i = 0; i < modules_.size(); ++i) timed(built_[i], [&] { modules_[i]->add_power(s); });
  EnthalpyUpdate u;
  bool integrated = false;
  for (std::size_t i = 0; i < modules_.size() && !integrated; ++i)
    timed(built_[i], [&] { integrated = modules_[i]->advance_enthalpy(s, u); });
  if (!integrated)
    timed("enthalpy_update", [&] {
      const HotBand band{s.active.pending_flags(), s.active.T_ref_K(), s.active.threshold_K()};
      u = advance_enthalpy(s.particles, *s.material, dt, s.active.rows(), s.active.size(), band, moving_geometry_);
    });
  s.ledger.evaporated_J += u.evaporated_J;
  s.ledger.plate_J += u.fixed_J;   // only the fixed plate bottom is Dirichlet in a scene
  // Particles outside the active set sit at T_initial: they bound the next conduction step too.
  s.min_rhoc_over_k = std::min(u.min_rhoc_over_k, s.material->rho(s.config.initial_T_K) *
                                                       s.material->cp(s.config.initial_T_K) /
                                                       s.material->k(s.config.initial_T_K));
  if (s.active.size() > 0) max_T_K_ = std::max(max_T_K_, u.max_T_K);
  const double t_new = s.t_s + dt;
  if (!u.finite) {
    status_ = "diverged";
    reason_ = fmt::format("non-finite temperature at t = {:g} s (step {})", t_new, steps_ + 1);
    s.t_s = t_new;
    ++steps_;
    return false;
  }
  for (std::size_t i = 0; i < modules_.size(); ++i) timed(built_[i], [&] { modules_[i]->after_update(s); });
  timed("metrics", [&] {
    history_->update(t_new, s.particles.T_K.data(), s.active.rows(), s.active.size(),
                     history_->interpolates_in_enthalpy() ? s.particles.H_J_per_kg.data() : nullptr);
    history_->record_melt_sites(s.particles.x_m.data(), s.particles.y_m.data(), s.particles.z_m.data(),
                                s.active.rows(), s.active.size());
    pool_length_->observe(metric_geometry(), s.particles.T_K.data(), s.active.rows(), s.active.size());
  });
  timed("active_set", [&] {
    if (u.newly_hot) s.active.activate_pending();
    s.active.sort_if_grown();
  });
  s.t_s = t_new;
  ++steps_;
  dt_min_s_ = steps_ == 1 ? dt : std::min(dt_min_s_, dt);
  dt_max_s_ = std::max(dt_max_s_, dt);
  dt_sum_s_ += dt;
  return true;
}

void Simulation::close_interval() {
  auto& s = *state_;
  s.ledger.stored_J = stored_enthalpy_J(s.particles) - s.ledger.initial_stored_J;
  const double err = s.ledger.balance_error_rel();
  max_balance_error_ = std::max(max_balance_error_, err);
  if (err > 1e-3 && status_ == "ok") {
    status_ = "diverged";
    reason_ = fmt::format("energy ledger does not close at t = {:g} s: balance error {:.3g} > 1e-3", s.t_s, err);
  }
}

void Simulation::write_snapshot(double t_s) {
  auto& s = *state_;
  auto& p = s.particles;
  io::SnapshotFields f;
  f.n = p.n;
  f.x_m = p.x_m.data();
  f.y_m = p.y_m.data();
  f.z_m = p.z_m.data();
  f.T_K = p.T_K.data();
  if (p.has(Field::liquid_fraction)) f.liquid_fraction = p.liquid_fraction.data();
  f.beta = s.phases.beta;
  f.alpha_ms = s.phases.alpha_ms;
  f.alpha_wid = s.phases.alpha_wid;
  f.alpha_gb = s.phases.alpha_gb;
  f.grain_id = p.grain_id.data();
  if (p.has(Field::velocity)) {
    f.vx_m_per_s = p.vx_m_per_s.data();
    f.vy_m_per_s = p.vy_m_per_s.data();
    f.vz_m_per_s = p.vz_m_per_s.data();
  }
  f.extra.push_back({"peak_T_K", history_->peak_T_K().data()});
  f.extra.push_back({"cooling_rate_transus_to_ms_K_per_s", history_->rate_transus_to_ms_K_per_s().data()});
  f.extra.push_back({"cooling_rate_solidification_K_per_s", history_->rate_at_solidification_K_per_s().data()});
  snapshots_->write(t_s, f);
}

nlohmann::json Simulation::run(const RunOptions& options) {
  auto& s = *state_;
  const auto run_start = clock::now();
  if (!options.out_dir.empty() && s.config.write_fields && !s.config.snapshots_s.empty())
    snapshots_ = std::make_unique<io::SnapshotWriter>(options.out_dir);
  while (!finished()) {
    const bool ok = step();
    bool interval = false;
    if (s.t_s >= next_interval_s_ * (1.0 - 1e-12) || finished()) {
      timed("ledger", [&] { close_interval(); });
      while (next_interval_s_ <= s.t_s * (1.0 + 1e-12)) next_interval_s_ += s.config.output_interval_s;
      interval = true;
    }
    if (snapshots_)
      while (next_snapshot_ < s.config.snapshots_s.size() && s.t_s >= s.config.snapshots_s[next_snapshot_] * (1 - 1e-12)) {
        synchronise();
        timed("output", [&] { write_snapshot(s.t_s); });
        ++next_snapshot_;
      }
    if (options.on_progress)
      options.on_progress({s.t_s, s.t_end_s, s.dt_s, std::chrono::duration<double>(clock::now() - run_start).count(),
                           steps_, s.active.size(), s.ledger.balance_error_rel(), interval, &dt_limited_by_});
    if (!ok) break;
  }
  timed("ledger", [&] { close_interval(); });
  synchronise();
  return summary();
}

void Simulation::synchronise() {
  for (std::size_t i = 0; i < modules_.size(); ++i) timed(built_[i], [&] { modules_[i]->synchronise(*state_); });
}

nlohmann::json Simulation::summary() const {
  const auto& s = *state_;
  const auto& p = s.particles;
  nlohmann::json j;
  j["status"] = status_;
  if (status_ != "ok") j["reason"] = reason_;
  // Melt pool, cooling rates, phases (solver/metrics).
  const metrics::ParticleGeometry geo = metric_geometry();
  metrics::MeltPoolOptions mo;
  mo.z_surface_m = s.z_surface_m;
  mo.z_bottom_m = s.z_bottom_m;
  mo.footprint = s.footprint;
  if (s.scene.contains("powder")) mo.layer_thickness_m = s.scene["powder"]["layer_thickness_m"].get<double>();
  j["melt_pool"] = metrics::to_json(metrics::melt_pool(geo, *history_, mo, *pool_length_));
  j["cooling_rate_K_per_s"] = metrics::to_json(metrics::cooling_rates(*history_));
  if (s.phases.beta) {
    const metrics::PhaseFractions fr{s.phases.beta, s.phases.alpha_ms, s.phases.alpha_wid, s.phases.alpha_gb};
    j["phases"] = metrics::to_json(metrics::phase_summary(fr, p.volume_m3.data(), p.n, *history_));
  } else {
    j["phases"] = nullptr;   // kinetics did not run
  }
  j["energy"] = s.ledger.to_json();
  j["energy"]["max_balance_error_rel"] = max_balance_error_;
  j["counts"] = {{"grains", s.grains}, {"particles", p.n}, {"steps", steps_}};
  nlohmann::json per_module = nlohmann::json::object();
  for (const auto& [k, v] : seconds_) per_module[k] = v;
  j["timing"] = {{"wall_s", std::chrono::duration<double>(clock::now() - start_).count()},
                 {"setup_s", setup_wall_s_},
                 {"per_module_s", per_module}};
  j["physics"] = s.enabled;
  nlohmann::json limits = nlohmann::json::object();
  for (const auto& [k, v] : dt_limited_by_) limits[k] = v;
  j["time_step"] = {{"min_s", dt_min_s_},
                    {"max_s", dt_max_s_},
                    {"mean_s", steps_ ? dt_sum_s_ / double(steps_) : 0.0},
                    {"steps_limited_by", limits}};
  j["simulated_s"] = s.t_s;
  j["active_set"] = {{"enabled", s.active.tracking()},
                     {"final_size", s.active.size()},
                     {"final_fraction", p.n ? double(s.active.size()) / double(p.n) : 0.0},
                     {"threshold_K", s.active.tracking() ? s.active.threshold_K() : 0.0}};
  nlohmann::json mods = nlohmann::json::object();
  for (std::size_t i = 0; i < modules_.size(); ++i) mods[built_[i]] = modules_[i]->report();
  j["modules"] = mods;
  for (const auto& m : modules_) m->contribute(j);
  nlohmann::json fields = nlohmann::json::object();
  for (const auto& e : p.registry.entries()) fields[e.name] = {{"bytes", e.bytes}, {"owner", e.owner}};
  j["fields"] = fields;
  j["numerics"] = {{"spacing_m", s.config.spacing_m}, {"h_m", s.config.h_m()}, {"kernel", sph::kernel_name(s.config.kernel)}};
  j["max_T_K"] = max_T_K_;
  const auto seed = s.scene.contains("powder") ? nlohmann::json(s.scene["powder"]["seed"]) : nlohmann::json(nullptr);
  j["provenance"] = {{"solver_version", kGitDescribe},
                     {"lpbf_version", kVersion},
                     {"scene_hash", sha256_hex(io::canonical_dump(s.scene))},
                     {"seed", seed}};
  if (!bed_provenance_.is_null()) j["provenance"]["bed"] = bed_provenance_;
  if (!auto_note_.empty()) j["physics_auto"] = auto_note_;
  return j;
}

}  // namespace lpbf::core
