#include "solver/sph/recoil.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <nlohmann/json.hpp>

#include "solver/sph/flow_region.hpp"

namespace lpbf::sph {

RecoilTotals recoil_on_surface(const RecoilLaw& law, const FlowConstants& c, const Periodicity& per,
                               const neighbors::PairList& pairs, const FlowBlock& b, const double* T_K_row,
                               const std::uint8_t* skip, RecoilRows& out) {
  for (auto* v : {&out.gx, &out.gy, &out.gz}) v->assign(b.n_fluid, 0.0);
  colour_gradient(c, per, pairs, b, out.gx.data(), out.gy.data(), out.gz.data());
  return recoil_on_surface(law, c, b, out.gx.data(), out.gy.data(), out.gz.data(), T_K_row, skip, out);
}

RecoilTotals recoil_on_surface(const RecoilLaw& law, const FlowConstants& c, const FlowBlock& b, const double* gx,
                               const double* gy, const double* gz, const double* T_K_row, const std::uint8_t* skip,
                               RecoilRows& out) {
  const std::size_t nf = b.n_fluid;
  for (auto* v : {&out.fx_N, &out.fy_N, &out.fz_N, &out.area_m2, &out.evaporation_W}) v->assign(nf, 0.0);
  const double thr = kSurfaceGradientThreshold / c.h_m, thr2 = thr * thr;
  RecoilTotals t;
  for (std::size_t a = 0; a < nf; ++a) {
    if (skip && skip[a]) continue;
    const double g2 = gx[a] * gx[a] + gy[a] * gy[a] + gz[a] * gz[a];
    if (g2 < thr2) continue;
    const double T = T_K_row[a], V2 = 2.0 * b.mass[a] / b.rho[a], A = V2 * std::sqrt(g2);
    const double pr = law.recoil_pressure_Pa(T);
    // -p A n with n = -grad c / |grad c|.
    out.fx_N[a] = pr * V2 * gx[a];
    out.fy_N[a] = pr * V2 * gy[a];
    out.fz_N[a] = pr * V2 * gz[a];
    out.area_m2[a] = A;
    out.evaporation_W[a] = law.evaporation_flux_W_per_m2(T) * A;
    t.force_N[0] += out.fx_N[a];
    t.force_N[1] += out.fy_N[a];
    t.force_N[2] += out.fz_N[a];
    t.area_m2 += A;
    t.evaporation_W += out.evaporation_W[a];
    t.max_pressure_Pa = std::max(t.max_pressure_Pa, pr);
    ++t.surface;
  }
  return t;
}

RecoilModule::RecoilModule(core::SimulationState& s)
    : law_(RecoilLaw::from_scene(s.scene)), dt_bound_s_(std::numeric_limits<double>::infinity()) {
  s.particles.require(core::Field::force, "recoil");
  s.particles.require(core::Field::power, "recoil");
}

double RecoilModule::stable_dt_s(const core::SimulationState&) const { return dt_bound_s_; }

void RecoilModule::after_update(core::SimulationState& s) {
  dt_bound_s_ = std::numeric_limits<double>::infinity();
  pending_ = {};
  rows_.area_m2.clear();
  const FlowRegion* flow = s.published.get<FlowRegion>();
  if (!flow || flow->fluid_rows() == 0) return;
  const FlowRegion& r = *flow;
  const std::size_t nf = r.fluid_rows();
  const auto& p = s.particles;
  T_row_.resize(nf);
  for (std::size_t a = 0; a < nf; ++a) T_row_[a] = p.T_K[r.global[a]];
  // melt_flow ran first in this stage: its region holds exactly the particles that flow now.
  pending_ = recoil_on_surface(law_, r.constants, r.block, r.colour_gx.data(), r.colour_gy.data(), r.colour_gz.data(),
                               T_row_.data(), nullptr, rows_);
  const double spacing = s.config.spacing_m;
  double dt_bound = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < nf; ++a) {
    if (rows_.area_m2[a] == 0.0) continue;
    const std::uint32_t i = r.global[a];
    const double slope = law_.evaporation_flux_slope(T_row_[a]) * rows_.area_m2[a];
    if (slope > 0.0) dt_bound = std::min(dt_bound, 0.5 * p.mass_kg[i] * s.material->cp(T_row_[a]) / slope);
    // melt_flow holds the force over the thermal step: a surface particle it pushes in must not
    // travel far under a force that no longer applies (0.5 (F/m) dt^2 <= p/10).
    const double F = std::sqrt(rows_.fx_N[a] * rows_.fx_N[a] + rows_.fy_N[a] * rows_.fy_N[a] + rows_.fz_N[a] * rows_.fz_N[a]);
    if (F > 0.0) dt_bound = std::min(dt_bound, std::sqrt(kHeldForceTravel * spacing * p.mass_kg[i] / F));
  }
  dt_bound_s_ = dt_bound;
}

void RecoilModule::add_power(core::SimulationState& s) {
  const FlowRegion* flow = s.published.get<FlowRegion>();
  if (rows_.area_m2.empty() || !flow) return;
  const FlowRegion& r = *flow;
  auto& p = s.particles;
  const double dt = s.dt_s;
  for (std::size_t a = 0; a < rows_.area_m2.size(); ++a) {
    if (rows_.area_m2[a] == 0.0) continue;
    const std::uint32_t i = r.global[a];
    p.fx_N[i] += rows_.fx_N[a];
    p.fy_N[i] += rows_.fy_N[a];
    p.fz_N[i] += rows_.fz_N[a];
    p.power_W[i] -= rows_.evaporation_W[a];
    max_T_K_ = std::max(max_T_K_, T_row_[a]);
  }
  const RecoilTotals& t = pending_;
  s.ledger.evaporated_J += t.evaporation_W * dt;
  evaporated_J_ += t.evaporation_W * dt;
  for (int k = 0; k < 3; ++k) impulse_N_s_[k] += t.force_N[k] * dt;
  max_pressure_Pa_ = std::max(max_pressure_Pa_, t.max_pressure_Pa);
  max_area_m2_ = std::max(max_area_m2_, t.area_m2);
  max_surface_particles_ = std::max(max_surface_particles_, t.surface);
  if (t.surface > 0) ++steps_;
}

nlohmann::json RecoilModule::report() const {
  return {{"impulse_N_s", {impulse_N_s_[0], impulse_N_s_[1], impulse_N_s_[2]}},
          {"max_recoil_pressure_Pa", max_pressure_Pa_},
          {"max_surface_T_K", max_T_K_},
          {"evaporated_J", evaporated_J_},
          {"max_liquid_surface_m2", max_area_m2_},
          {"max_surface_particles", max_surface_particles_},
          {"steps_with_recoil", steps_},
          {"boiling_K", law_.boiling_K},
          {"vaporisation_heat_J_per_kg", law_.vaporisation_heat_J_per_kg},
          {"molar_mass_kg_per_mol", law_.molar_mass_kg_per_mol}};
}

std::unique_ptr<core::Module> make_recoil(core::SimulationState& s) { return std::make_unique<RecoilModule>(s); }

core::ModuleSpec recoil_module() {
  core::ModuleSpec m{"recoil",
                     "Clausius-Clapeyron recoil pressure and Hertz-Knudsen evaporation on the liquid surface",
                     {core::Field::temperature, core::Field::power, core::Field::force},
                     {"melt_flow"},
                     true,
                     "",
                     true,
                     &make_recoil};
  m.evaporates = true;
  return m;
}

}  // namespace lpbf::sph
