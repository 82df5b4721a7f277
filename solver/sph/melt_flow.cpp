#include "solver/sph/melt_flow.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "solver/laser/scan_path.hpp"
#include "solver/sph/conduction_operator.hpp"
#include "solver/sph/particle_shifting.hpp"

namespace lpbf::sph {

using core::Field;
using core::kLiquidGrain;
using core::kPlateGrain;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

FlowConstants flow_constants(const core::SimulationState& s) {
  const auto& cfg = s.config;
  const auto& num = s.scene.at("numerics");
  FlowConstants c;
  c.kernel = cfg.kernel;
  c.h_m = cfg.h_m();
  c.rho0_kg_per_m3 = s.material->rho(cfg.initial_T_K);
  c.c0_m_per_s = num.at("sound_speed_m_per_s").get<double>();
  c.cfl = num.at("flow_cfl").get<double>();
  c.delta = num.at("density_diffusion").get<double>();
  c.density_band = num.at("flow_density_band").get<double>();
  const auto g = s.scene.at("domain").at("gravity_m_per_s2").get<std::vector<double>>();
  for (int a = 0; a < 3; ++a) c.gravity[a] = g.at(static_cast<std::size_t>(a));
  if (cfg.laplacian_correction) {
    c.laplacian_scale = 1.0 / lattice_laplacian_moment(cfg.kernel, cfg.smoothing_ratio);
    c.gradient_scale = 1.0 / lattice_gradient_moment(cfg.kernel, cfg.smoothing_ratio);
  }
  return c;
}
}  // namespace

MeltFlowModule::MeltFlowModule(core::SimulationState& s)
    : viscosity_(ViscositySpec::from_scene(s.scene)), skin_m_(s.config.verlet_skin_ratio * s.config.spacing_m),
      wall_forces_(s.is_enabled("grain_contact")),
      incremental_(s.scene.at("numerics").at("flow_region_updates").get<std::string>() == "incremental"),
      updates_(flow_constants(s).support_m() + skin_m_, skin_m_),
      depression_(laser::ScanPath::from_scene(s.scene).end_s()) {
  auto& p = s.particles;
  p.require(Field::velocity, "melt_flow");
  p.require(Field::force, "melt_flow");
  region_.constants = flow_constants(s);
  region_.periodicity = Periodicity::of(s.box);
  density_.assign(p.n, region_.constants.rho0_kg_per_m3);
  row_of_.assign(p.n, -1);
  // A box too narrow for the updates' cells (3 per periodic side) builds the region afresh.
  incremental_ = incremental_ && RegionUpdates::fits(s.box, region_.constants.support_m() + skin_m_, skin_m_);
  p.registry.record("melt_flow.density", "melt_flow", p.n * sizeof(double), [this](const auto& o) {
    core::permute_vector(density_, o);
    updates_.reset();   // the list is by particle index
  });
  // row_of_, and the updates' particle -> list slot, cell and bin entry (the rebuild: a mark).
  p.registry.record("melt_flow.region_index", "melt_flow",
                    p.n * (incremental_ ? 4 * sizeof(std::int32_t) : sizeof(std::int32_t) + 1));
  for (std::int32_t g : p.grain_id) next_body_ = std::max(next_body_, g + 1);
  s.published.set<FlowRegion>(&region_);
}

double MeltFlowModule::stable_dt_s(const core::SimulationState& s) const {
  // A thermal step moves no fluid particle by more than p/2 (conduction and the laser see the
  // geometry once per thermal step).
  if (fluid_.empty() || v_step_bound_ <= 0.0) return kInf;
  return 0.5 * s.config.spacing_m / v_step_bound_;
}

std::int32_t MeltFlowModule::body_to_join(const core::SimulationState& s, std::uint32_t a) const {
  const std::int32_t row = row_of_[a];
  if (row < 0) return next_body_;
  const auto& b = region_.block;
  const auto& per = region_.periodicity;
  const double S2 = region_.constants.support_m() * region_.constants.support_m();
  double best = kInf;
  std::int32_t body = next_body_;
  const auto r = static_cast<std::size_t>(row);
  for (std::size_t j = region_.pairs.row_start[r]; j < region_.pairs.row_start[r + 1]; ++j) {
    const std::uint32_t c = region_.pairs.col[j];
    const std::int32_t g = s.particles.grain_id[region_.global[c]];
    if (g == kLiquidGrain || g == core::kDepartedGrain) continue;
    double dx = b.x[r] - b.x[c], dy = b.y[r] - b.y[c];
    const double dz = b.z[r] - b.z[c];
    if (per.length[0] > 0.0) dx -= per.length[0] * std::round(dx / per.length[0]);
    if (per.length[1] > 0.0) dy -= per.length[1] * std::round(dy / per.length[1]);
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 >= S2) continue;
    if (d2 < best || (d2 == best && g < body)) {
      best = d2;
      body = g;
    }
  }
  return body;
}

void MeltFlowModule::park_departed(core::SimulationState& s) {
  auto& p = s.particles;
  const auto reach = s.footprint.grown(region_.constants.support_m());
  bool any = false;
  for (std::uint32_t a : fluid_) {
    if (reach.contains(p.x_m[a], p.y_m[a], p.z_m[a])) continue;
    ++departed_count_;
    any = true;
    s.regrouped.push_back({a, kLiquidGrain, core::kDepartedGrain});
    p.grain_id[a] = core::kDepartedGrain;
    p.vx_m_per_s[a] = p.vy_m_per_s[a] = p.vz_m_per_s[a] = 0.0;
    p.fx_N[a] = p.fy_N[a] = p.fz_N[a] = 0.0;
    density_[a] = region_.constants.rho0_kg_per_m3;
  }
  if (!any) return;
  fluid_.erase(std::remove_if(fluid_.begin(), fluid_.end(), [&](std::uint32_t a) { return p.grain_id[a] == core::kDepartedGrain; }), fluid_.end());
  region_valid_ = false;
}

void MeltFlowModule::update_membership(core::SimulationState& s) {
  auto& p = s.particles;
  s.regrouped.clear();
  const std::uint32_t* rows = s.active.rows();
  const std::size_t n = s.active.size();
  std::vector<std::uint32_t> melt, freeze;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t a = rows[i];
    const double fl = p.liquid_fraction[a];
    if (p.grain_id[a] == kLiquidGrain) {
      if (fl <= 0.0) freeze.push_back(a);
    } else if (fl > 0.0 && !(p.flags[a] & core::flag::fixed_T) && p.grain_id[a] != core::kDepartedGrain) {
      melt.push_back(a);
    }
  }
  if (melt.empty() && freeze.empty()) return;
  const double rho0 = region_.constants.rho0_kg_per_m3;
  // Freeze first, one by one: a particle that froze is a solid for the next one (a droplet
  // freezing through builds one body, not one per particle).
  std::sort(freeze.begin(), freeze.end());
  for (std::uint32_t a : freeze) {
    const std::int32_t body = body_to_join(s, a);
    if (body == next_body_) {
      ++next_body_;
      ++new_bodies_;
    }
    p.grain_id[a] = body;
    s.regrouped.push_back({a, kLiquidGrain, body});
    if (!(wall_forces_ && body >= 0)) p.vx_m_per_s[a] = p.vy_m_per_s[a] = p.vz_m_per_s[a] = 0.0;
    p.fx_N[a] = p.fy_N[a] = p.fz_N[a] = 0.0;
    density_[a] = rho0;
    ++frozen_;
  }
  if (!freeze.empty())
    fluid_.erase(std::remove_if(fluid_.begin(), fluid_.end(), [&](std::uint32_t a) { return p.grain_id[a] != kLiquidGrain; }),
                 fluid_.end());
  for (std::uint32_t a : melt) {
    s.regrouped.push_back({a, p.grain_id[a], kLiquidGrain});
    p.grain_id[a] = kLiquidGrain;
    density_[a] = rho0;
    fluid_.push_back(a);
    ++melted_;
  }
  max_fluid_ = std::max(max_fluid_, fluid_.size());
  region_valid_ = false;
}

void MeltFlowModule::build_region(core::SimulationState& s) {
  const auto& p = s.particles;
  for (std::uint32_t g : region_.global) row_of_[g] = -1;
  region_.global.clear();
  region_valid_ = true;
  displacement_bound_m_ = 0.0;
  auto& b = region_.block;
  if (fluid_.empty()) {
    b.resize(0, 0);
    region_.pairs.row_start.assign(1, 0);
    region_.pairs.col.clear();
    updates_.reset();
    return;
  }
  ++region_builds_;
  const double R = region_.constants.support_m() + skin_m_;
  std::sort(fluid_.begin(), fluid_.end());
  const RegionSource src{p.x_m.data(), p.y_m.data(), p.z_m.data(), p.grain_id.data(), p.n};
  std::size_t nf = 0;
  const RegionRows rows{region_.global, nf, region_.pairs};
  // Grains move by the module's bound on their motion (add_solid_motion), not named one by one:
  // naming every particle of the awake grains searched 12x the rows on the p = 5 um track.
  if (incremental_)
    updates_.update(src, s.box, fluid_, rows);
  else
    rebuild_.build(src, s.box, fluid_, R, rows);
  b.resize(region_.global.size(), nf);
  region_rows_searched_ += incremental_ ? updates_.last_searched() : b.n;
  load_rows(s);
  max_rows_ = std::max(max_rows_, b.n);
}

void MeltFlowModule::load_rows(const core::SimulationState& s) {
  const auto& p = s.particles;
  auto& b = region_.block;
  const double rho0 = region_.constants.rho0_kg_per_m3;
  for (std::size_t r = 0; r < b.n; ++r) {
    const std::uint32_t g = region_.global[r];
    row_of_[g] = static_cast<std::int32_t>(r);
    load_kinematics(p, g, b, r);
    b.rho[r] = r < b.n_fluid ? density_[g] : rho0;
    b.mass[r] = p.mass_kg[g];
    b.mu[r] = 0.0;
    b.ext_ax[r] = b.ext_ay[r] = b.ext_az[r] = 0.0;
    b.impulse_x[r] = b.impulse_y[r] = b.impulse_z[r] = 0.0;
  }
}

void MeltFlowModule::gather_walls(core::SimulationState& s) {
  // Grains may have moved since the last step (grain_contact): walls follow their particles.
  const auto& p = s.particles;
  auto& b = region_.block;
  double d2 = 0.0;
  for (std::size_t w = b.n_fluid; w < b.n; ++w) {
    const std::uint32_t g = region_.global[w];
    const double dx = s.box.wrap(0, p.x_m[g] - b.x[w]), dy = s.box.wrap(1, p.y_m[g] - b.y[w]), dz = p.z_m[g] - b.z[w];
    d2 = std::max(d2, dx * dx + dy * dy + dz * dz);
    load_kinematics(p, g, b, w);
  }
  displacement_bound_m_ += std::sqrt(d2);
  updates_.add_solid_motion(std::sqrt(d2));
}

void MeltFlowModule::scatter(core::SimulationState& s) {
  auto& p = s.particles;
  auto& b = region_.block;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    const std::uint32_t g = region_.global[a];
    store_kinematics(b, a, p, g);
    density_[g] = b.rho[a];
  }
}

namespace {
// The external force of the thermal step (recoil) as an acceleration held over the step.
void held_accelerations(const core::ParticleStore& p, const FlowRegion& region, FlowBlock& b) {
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    const std::uint32_t g = region.global[a];
    b.ext_ax[a] = p.fx_N[g] / p.mass_kg[g];
    b.ext_ay[a] = p.fy_N[g] / p.mass_kg[g];
    b.ext_az[a] = p.fz_N[g] / p.mass_kg[g];
  }
}
// Per thermal step: viscosity from T and the liquid fraction, and the held force.
void step_properties(const core::ParticleStore& p, const Viscosity& visc, const FlowRegion& region, FlowBlock& b) {
  for (std::size_t a = 0; a < b.n_fluid; ++a) b.mu[a] = visc.of(p.T_K[region.global[a]], p.liquid_fraction[region.global[a]]);
  held_accelerations(p, region, b);
}
}  // namespace

void MeltFlowModule::sub_cycle(core::SimulationState& s) {
  const auto& c = region_.constants;
  const auto& per = region_.periodicity;
  auto& b = region_.block;
  const double dtT = s.dt_s;
  step_properties(s.particles, viscosity_, region_, b);
  // Forces at the flow rate (surface_tension) on top of the held ones, at the current positions.
  FlowForces* forces = s.published.get<FlowForces>();
  const auto flow_rate_forces = [&] {
    if (!forces) return;
    held_accelerations(s.particles, region_, b);
    forces->add_accelerations(s, region_);
  };
  flow_rate_forces();
  momentum_rates(c, per, region_.pairs, b, wall_forces_);
  FlowSolids* solids = wall_forces_ ? s.published.get<FlowSolids>() : nullptr;
  if (solids) solids->begin_flow(s);
  ParticleShifting* shifting = s.published.get<ParticleShifting>();   // surface_tension.particle_shifting
  double t = 0.0;
  while (t < dtT) {
    double bound = flow_limits(c, b).dt_s();
    const bool force_limited = forces && forces->sub_step_bound_s() < bound;
    if (force_limited) bound = forces->sub_step_bound_s();
    const double left = dtT - t;
    double dt = bound;
    if (left <= bound * (1.0 + 1e-9)) dt = left;
    else if (left < 2.0 * bound) dt = 0.5 * left;   // no sliver of a last sub-step
    flow_sub_step(c, per, region_.pairs, b, dt, wall_forces_, displacement_bound_m_, [&] {
      // The grains the melt pushes move with it, under the wall forces of the sub-step's start.
      if (solids) {
        const double moved_m = solids->advance_with_flow(s, region_, dt);
        displacement_bound_m_ += moved_m;
        updates_.add_solid_motion(moved_m);
      }
      if (shifting) displacement_bound_m_ += shifting->shift(c, per, region_.pairs, b, dt);
      if (2.0 * displacement_bound_m_ > skin_m_) {
        // Fluid may have come within reach of solids outside the region: rebuild it around the
        // current state.
        scatter(s);
        build_region(s);
        step_properties(s.particles, viscosity_, region_, b);
      }
      flow_rate_forces();
    });
    t = dt == left ? dtT : t + dt;
    if (forces) forces->count_sub_step(force_limited);
    ++sub_steps_;
    dt_min_s_ = sub_steps_ == 1 ? dt : std::min(dt_min_s_, dt);
    dt_max_s_ = std::max(dt_max_s_, dt);
  }
  flow_time_s_ += dtT;
  ++thermal_steps_with_flow_;
  density_limited_ += b.density_limited;
  density_limited_low_ += b.density_limited_low;
  b.density_limited = b.density_limited_low = 0;
  // How many fluid particles sit at the band's edge at once tells a few stuck particles (each
  // counts once per sub-step) from a melt compressed as a whole.
  const double edge_lo = c.rho_min_kg_per_m3(), edge_hi = c.rho_max_kg_per_m3();
  std::size_t at_band = 0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) at_band += b.rho[a] <= edge_lo || b.rho[a] >= edge_hi;
  max_at_density_band_ = std::max(max_at_density_band_, at_band);
  const auto L = flow_limits(c, b);
  v_max_seen_ = L.v_max;
  // The speed that bounds the thermal step (p/2 per step). Conduction between two particles
  // changes with their relative motion (a droplet in flight moves rigidly): neighbours may part
  // or pass by one spacing per step, as grain_contact allows its candidate pairs. A particle
  // under the held external force (recoil: a force in the store) must not run far from where that force
  // was computed: there its own speed counts, p/2 per step.
  double hot2 = 0.0, rel2 = 0.0;
  const auto& p = s.particles;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    const std::uint32_t g = region_.global[a];
    if (p.fx_N[g] != 0.0 || p.fy_N[g] != 0.0 || p.fz_N[g] != 0.0)
      hot2 = std::max(hot2, b.vx[a] * b.vx[a] + b.vy[a] * b.vy[a] + b.vz[a] * b.vz[a]);
    for (std::size_t k = region_.pairs.row_start[a]; k < region_.pairs.row_start[a + 1]; ++k) {
      const std::size_t j = region_.pairs.col[k];
      const double dx = b.vx[a] - b.vx[j], dy = b.vy[a] - b.vy[j], dz = b.vz[a] - b.vz[j];
      rel2 = std::max(rel2, dx * dx + dy * dy + dz * dz);
    }
  }
  v_step_bound_ = std::max(std::sqrt(hot2), 0.5 * std::sqrt(rel2));
  double derr = 0.0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) derr = std::max(derr, std::abs(b.rho[a] / c.rho0_kg_per_m3 - 1.0));
  density_error_max_ = std::max(density_error_max_, derr);
}

void MeltFlowModule::after_update(core::SimulationState& s) {
  update_membership(s);
  park_departed(s);
  if (fluid_.empty()) {
    if (!region_.global.empty()) build_region(s);   // the last fluid froze: drop the region
    measure_surface(s);
    v_max_seen_ = v_step_bound_ = 0.0;
    return;
  }
  if (region_valid_) gather_walls(s);
  if (!region_valid_ || 2.0 * displacement_bound_m_ > skin_m_) build_region(s);
  sub_cycle(s);
  scatter(s);
  auto& p = s.particles;
  for (std::uint32_t a : fluid_) p.fx_N[a] = p.fy_N[a] = p.fz_N[a] = 0.0;   // recoil consumed
  park_departed(s);   // what this step's flow carried out of the domain stops here, not a step later
  ++s.geometry_version;
  measure_surface(s);
}

void MeltFlowModule::measure_surface(const core::SimulationState& s) {
  const auto& b = region_.block;
  const std::size_t nf = b.n_fluid;
  for (auto* g : {&region_.colour_gx, &region_.colour_gy, &region_.colour_gz}) g->resize(nf);
  const double t_end = s.t_s + s.dt_s;   // after_update runs before the clock advances
  if (nf == 0) {
    depression_.add(t_end, s.dt_s, {});
    return;
  }
  colour_gradient(region_.constants, region_.periodicity, region_.pairs, b, region_.colour_gx.data(),
                  region_.colour_gy.data(), region_.colour_gz.data());
  volume_scratch_.resize(nf);
  for (std::size_t a = 0; a < nf; ++a) volume_scratch_[a] = b.mass[a] / b.rho[a];
  const metrics::InterfaceRows rows{b.x.data(),
                                    b.y.data(),
                                    b.z.data(),
                                    volume_scratch_.data(),
                                    region_.colour_gx.data(),
                                    region_.colour_gy.data(),
                                    region_.colour_gz.data(),
                                    nf,
                                    region_.constants.h_m,
                                    s.footprint};
  depression_.add(t_end, s.dt_s, metrics::vapour_depression(rows, s.z_surface_m));
}

void MeltFlowModule::contribute(nlohmann::json& summary) const {
  summary["melt_pool"]["keyhole_depth_m"] = depression_.steady_mean_m();
}

nlohmann::json MeltFlowModule::report() const {
  const auto& c = region_.constants;
  return {{"sub_steps", sub_steps_},
          {"flow_time_s", flow_time_s_},
          {"thermal_steps_with_flow", thermal_steps_with_flow_},
          {"sub_step_min_s", dt_min_s_},
          {"sub_step_max_s", dt_max_s_},
          {"region_builds", region_builds_},
          {"region_updates", incremental_ ? "incremental" : "rebuild"},
          {"region_fresh_builds", incremental_ ? updates_.fresh_builds() : region_builds_},
          {"region_fresh_builds_for_solid_motion", updates_.drift_fresh_builds()},
          {"region_rows_searched", region_rows_searched_},
          {"melted", melted_},
          {"frozen", frozen_},
          {"new_bodies", new_bodies_},
          {"departed_domain", departed_count_},
          {"max_fluid_particles", max_fluid_},
          {"max_region_rows", max_rows_},
          {"max_density_error_rel", density_error_max_},
          {"density_band_rel", c.density_band},
          {"density_limited_updates", density_limited_},
          {"density_limited_low_updates", density_limited_low_},
          {"max_fluid_particles_at_density_band", max_at_density_band_},
          {"final_v_max_m_per_s", v_max_seen_},
          {"final_v_step_bound_m_per_s", v_step_bound_},
          {"sound_speed_m_per_s", c.c0_m_per_s},
          {"rest_density_kg_per_m3", c.rho0_kg_per_m3},
          {"viscosity_activation_K", viscosity_.activation_K()},
          {"viscosity_prefactor_Pa_s", viscosity_.prefactor_Pa_s()},
          {"vapour_depression", depression_.to_json()}};
}

std::unique_ptr<core::Module> make_melt_flow(core::SimulationState& s) { return std::make_unique<MeltFlowModule>(s); }

core::ModuleSpec melt_flow_module() {
  core::ModuleSpec m{"melt_flow",
                     "weakly compressible SPH flow of the melt (sub-cycled where liquid)",
                     {core::Field::velocity, core::Field::force},
                     {"conduction", "phase_change"},
                     true,
                     "",
                     true,
                     &make_melt_flow};
  using K = core::KeyType;
  using nlohmann::json;
  m.parameters = {
      {"material.emissivity",
       {
          {"material.viscosity_Pa_s", K::Number, nullptr, 0.0, 1e6, true, {}, 0, "pin the melt viscosity to a constant; unset: Arrhenius law with the mushy cap [Pa s]"},
          {"material.viscosity_at_liquidus_Pa_s", K::Number, 3.3e-3, 0.0, 1e3, true, {}, 0, "Arrhenius anchor: liquid viscosity at material.liquidus_K [Pa s]"},
          {"material.viscosity_high_T_K", K::Number, 3100.0, 0.0, 1e5, true, {}, 0, "Arrhenius anchor temperature (the reference paper's boiling point) [K]"},
          {"material.viscosity_at_high_T_Pa_s", K::Number, 0.61e-3, 0.0, 1e3, true, {}, 0, "Arrhenius anchor: liquid viscosity at material.viscosity_high_T_K [Pa s]"},
          {"material.mushy_viscosity_cap_Pa_s", K::Number, 10e-3, 0.0, 1e3, true, {}, 0, "upper limit of the mushy-zone (Krieger-Dougherty) viscosity, as in the reference paper [Pa s]"},
       }},
      {"numerics.radiation_rays",
       {
          {"numerics.sound_speed_m_per_s", K::Number, 30.0, 0.0, 1e4, true, {}, 0, "artificial sound speed c_0 of the Tait EOS (melt_flow); keep c_0 >= 10 |v|max for |drho|/rho < 1 % [m/s]"},
          {"numerics.flow_cfl", K::Number, 0.25, 1e-3, 1.0, false, {}, 0, "flow sub-step: dt <= flow_cfl h / (c_0 + |v|max) (physics.md 3.4)"},
          {"numerics.flow_density_band", K::Number, 0.3, 0.0, 1.0, true, {}, 0, "melt density held within rho_0 (1 +- this): a numerical limiter, counted in modules.melt_flow.density_limited_updates"},
          {"numerics.density_diffusion", K::Number, 0.1, 0.0, 1.0, false, {}, 0, "delta of the delta-SPH density diffusion (0: off)"},
          {"numerics.flow_region_updates", K::String, "incremental", {}, {}, false, {"incremental", "rebuild"}, 0, "melt_flow's region and pairs: incremental (re-search only what melted, froze or moved past skin/2 of its reference) or rebuild (from scratch each time); same rows and pair sets (docs/melt-flow.md)"},
       }},
  };
  return m;
}

}  // namespace lpbf::sph
