#include "solver/io/scene_schema.hpp"

#include <algorithm>
#include <limits>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/base/spelling.hpp"
#include "solver/core/module.hpp"

namespace lpbf::io {

using nlohmann::json;
using K = KeyType;

namespace {

// The keys no single module owns. Defaults follow the reference paper (Cummins et al. 2021) and
// physics.md; units in the names.
std::vector<SceneKey> general_keys() {
  return {
      // [domain]
      {"domain.size_m", K::NumberList, json::array({0.7e-3, 0.36e-3}), 1e-6, 0.1, false, {}, 2, "x, y extent of the tile [m]"},
      {"domain.plate_thickness_m", K::Number, 160e-6, 0.0, 0.1, false, {}, 0, "SPH-resolved substrate below z = 0 [m]"},
      {"domain.plate_bottom", K::String, "sink", {}, {}, false, {"sink", "adiabatic", "fixed"}, 0, "bottom boundary of the resolved plate"},
      {"domain.plate_graded_depth_m", K::Number, 0.0, 0.0, 0.1, false, {"auto"}, 0, "graded plate: below this depth under the plate top the lattice spacing doubles (2p, 4p, ...) down to the bottom; 0: uniform at p; \"auto\": twice the Eagar-Tsai pool depth of the scene's laser, uniform if the plate is too thin for that [m]"},
      {"domain.plate_graded_levels", K::Integer, 3, 1.0, 8.0, false, {}, 0, "graded plate: at most this many doublings of the spacing"},
      {"domain.plate_graded_layer_cells", K::Integer, 4, 2.0, 64.0, false, {}, 0, "graded plate: each layer of spacing 2^k p is at least this many of its own spacings thick before the next doubling"},
      {"domain.sides", K::String, "adiabatic", {}, {}, false, {"adiabatic", "periodic"}, 0, "lateral boundaries"},
      {"domain.ambient_T_K", K::Number, 300.0, 0.0, 1e4, true, {}, 0, "chamber temperature for radiation [K]"},
      {"domain.plate_T_K", K::Number, 300.0, 0.0, 1e4, true, {}, 0, "far-field plate temperature of the sink [K]"},
      {"domain.gravity_m_per_s2", K::NumberList, json::array({0.0, 0.0, -9.81}), {}, {}, false, {}, 3, "gravitational acceleration acting on the melt and on moving grains [m/s^2]"},
      {"domain.ambient_pressure_Pa", K::Number, 101325.0, 0.0, 1e8, true, {}, 0, "chamber pressure p_atm of the recoil law (physics.md 5) [Pa]"},
      // [material]  (null = temperature-dependent preset value; a number pins the property)
      {"material.preset", K::String, "Ti-6Al-4V", {}, {}, false, {"Ti-6Al-4V"}, 0, "property set (physics.md section 4)"},
      {"material.conductivity_W_per_mK", K::Number, nullptr, 0.0, 1e4, true, {}, 0, "pin k to a constant [W/(m K)]"},
      {"material.density_kg_per_m3", K::Number, nullptr, 0.0, 1e5, true, {}, 0, "pin rho to a constant [kg/m^3]"},
      {"material.specific_heat_J_per_kgK", K::Number, nullptr, 0.0, 1e5, true, {}, 0, "pin c_p to a constant [J/(kg K)]"},
      {"material.latent_heat_J_per_kg", K::Number, 286e3, 0.0, 1e8, false, {}, 0, "latent heat of fusion [J/kg]"},
      {"material.solidus_K", K::Number, 1878.0, 0.0, 1e4, true, {}, 0, "solidus [K]"},
      {"material.liquidus_K", K::Number, 1933.0, 0.0, 1e4, true, {}, 0, "liquidus [K]"},
      {"material.boiling_K", K::Number, 3100.0, 0.0, 1e5, true, {}, 0, "boiling temperature (recoil, evaporation cap) [K]"},
      {"material.absorptivity", K::Number, 0.35, 0.0, 1.0, false, {}, 0, "laser absorptivity A"},
      {"material.emissivity", K::Number, 0.32, 0.0, 1.0, false, {}, 0, "total hemispherical emissivity"},
      // recoil and evaporation (physics.md 5); melt_flow's viscosity keys are its own (melt_flow.cpp)
      {"material.vaporisation_heat_J_per_kg", K::Number, 8.84e6, 0.0, 1e9, true, {}, 0, "latent heat of vaporisation L_v (recoil, evaporative loss) [J/kg]"},
      {"material.molar_mass_kg_per_mol", K::Number, 0.0479, 0.0, 1.0, true, {}, 0, "molar mass M of the vapour (pure Ti; mole-weighted Ti-6Al-4V: 0.04585) [kg/mol]"},
      {"material.temperature_cap_K", K::Number, nullptr, 0.0, 1e5, true, {}, 0, "enthalpy cap: energy above H(T_cap) is booked as evaporated; unset: material.boiling_K, or 1.5 boiling_K with recoil or evaporation (Hertz-Knudsen evaporation then limits T) [K]"},
      // [powder]  (optional table: absent = bare plate)
      {"powder.layer_thickness_m", K::Number, 50e-6, 0.0, 1e-2, true, {}, 0, "layer height above the plate [m]"},
      {"powder.diameter_m", K::NumberList, json::array({35e-6, 40e-6}), 0.0, 1e-2, true, {}, 2, "grain size range [m]"},
      {"powder.shape_m", K::NumberList, json::array({2.5, 3.0}), 2.0, 100.0, false, {}, 2, "super-quadric exponent range (>= 2)"},
      {"powder.aspect", K::NumberList, json::array({1.0, 1.0}), 0.0, 10.0, true, {}, 2, "b/a and c/a range"},
      {"powder.method", K::String, "rain", {}, {}, false, {"rain", "rake", "file"}, 0, "bed generation method"},
      {"powder.bed_file", K::String, "", {}, {}, false, {}, 0, "bed HDF5 with method = \"file\""},
      {"powder.seed", K::Integer, 1, 0.0, {}, false, {}, 0, "seed of the grain population and deposition"},
      // [powder] DEM contact model and bed making (physics.md 9; solver/dem)
      {"powder.restitution", K::Number, 0.5, 0.0, 1.0, true, {}, 0, "normal restitution coefficient e_n (grain-grain, grain-plate)"},
      {"powder.friction", K::Number, 0.4, 0.0, 10.0, false, {}, 0, "Coulomb friction coefficient mu"},
      {"powder.rolling_friction", K::Number, 0.05, 0.0, 1.0, false, {}, 0, "rolling/twisting resistance mu_r (EPSD2); lets near-round grains come to rest"},
      {"powder.cohesion_J_per_m3", K::Number, 0.0, 0.0, 1e9, false, {}, 0, "SJKR cohesion energy density k_c, 0 = cohesionless [J/m^3]"},
      {"powder.stiffness_N_per_m", K::Number, nullptr, 0.0, 1e9, true, {}, 0, "normal contact stiffness k_n; unset: from max_overlap_rel at the impact speed [N/m]"},
      {"powder.max_overlap_rel", K::Number, 0.01, 0.0, 0.1, true, {}, 0, "overlap allowed at the impact speed / grain radius (sets the automatic stiffness)"},
      {"powder.steps_per_contact", K::Number, 20.0, 10.0, 1e4, false, {}, 0, "DEM time step = contact time / this"},
      {"powder.settle_kinetic_energy_rel", K::Number, 1e-5, 0.0, 1.0, true, {}, 0, "settled: mean kinetic energy per grain < this x grain weight x diameter"},
      {"powder.settle_max_s", K::Number, 0.05, 0.0, 10.0, true, {}, 0, "longest simulated settling per phase; then the bed is reported unsettled [s]"},
      {"powder.recoater", K::String, "double_toothed", {}, {}, false, {"double_toothed", "blade"}, 0, "recoater for method = \"rake\""},
      {"powder.rake_speed_m_per_s", K::Number, 0.23, 0.0, 10.0, true, {}, 0, "recoater speed [m/s]"},
      {"powder.rake_spacing_m", K::Number, 2.5e-3, 0.0, 0.1, true, {}, 0, "distance between the two rakes [m]"},
      {"powder.rake_tooth_width_m", K::Number, 750e-6, 0.0, 0.1, true, {}, 0, "rake tooth width across the spreading direction [m]"},
      {"powder.rake_tooth_gap_m", K::Number, 250e-6, 0.0, 0.1, true, {}, 0, "gap between rake teeth [m]"},
      {"powder.rake_thickness_m", K::Number, 200e-6, 0.0, 0.1, true, {}, 0, "rake blade thickness along the spreading direction [m]"},
      {"powder.rake_heap_factor", K::Number, 2.0, 0.0, 100.0, true, {}, 0, "heap powder / powder of one full layer on the tile"},
      // [laser]
      {"laser.power_W", K::Number, 114.0, 0.0, 1e5, false, {}, 0, "beam power [W]"},
      {"laser.spot_diameter_m", K::Number, 150e-6, 0.0, 1e-2, true, {}, 0, "1/e^2 beam diameter [m]"},
      {"laser.speed_m_per_s", K::Number, 0.6, 0.0, 1e3, true, {}, 0, "scan speed [m/s]"},
      {"laser.path", K::PointList, json::array({json::array({0.1e-3, 0.18e-3}), json::array({0.6e-3, 0.18e-3})}), {}, {}, false, {}, 0, "polyline (x, y) [m]"},
      {"laser.pattern", K::String, "", {}, {}, false, {"", "square_sawtooth"}, 0, "named exposure replacing laser.path"},
      {"laser.pattern_size_m", K::Number, 0.6e-3, 0.0, 0.1, true, {}, 0, "side of the square_sawtooth outer square (paper: 0.6 mm, 14 ms at 0.6 m/s) [m]"},
      {"laser.pattern_origin_m", K::NumberList, nullptr, {}, {}, false, {}, 2, "lower-left corner (x, y) of the pattern's square; unset: centred in domain.size_m [m]"},
      {"laser.ray_pitch_m", K::Number, nullptr, 0.0, 1e-3, true, {}, 0, "ray grid pitch; unset: numerics.spacing_m / 2 [m]"},
      {"laser.ray_extent_radii", K::Number, 3.0, 1.0, 10.0, false, {}, 0, "rays cover r <= this many 1/e^2 radii"},
      {"laser.cool_down_s", K::Number, 8e-3, 0.0, 10.0, false, {}, 0, "simulated time after the laser stops [s]"},
      // [numerics]  (step factors bounded below: a tiny factor only makes a case that never ends)
      {"numerics.spacing_m", K::Number, 5e-6, 0.0, 1e-3, true, {}, 0, "SPH particle spacing p [m]"},
      {"numerics.initial_T_K", K::Number, 300.0, 0.0, 1e4, true, {}, 0, "initial temperature [K]"},
      {"numerics.smoothing_ratio", K::Number, 1.3, 1.0, 3.0, false, {}, 0, "SPH smoothing length h / p (support 2h)"},
      {"numerics.kernel", K::String, "wendland_c2", {}, {}, false, {"wendland_c2", "cubic_spline"}, 0, "SPH kernel"},
      {"numerics.laplacian_correction", K::Boolean, true, {}, {}, false, {}, 0, "scale conduction weights so the lattice Laplacian is exact (one scalar)"},
      {"numerics.conduction_dt_factor", K::Number, 0.1, 1e-3, 1.0, false, {}, 0, "C_d of dt <= C_d rho c h^2 / k (physics.md 2.3)"},
      {"numerics.conduction_integrator", K::String, "explicit", {}, {}, false, {"explicit", "rkl2"}, 0, "explicit: one sweep per step within C_d rho c h^2 / k; rkl2: Runge-Kutta-Legendre super-steps past it (docs/thermal-solver.md)"},
      {"numerics.rkl2_max_stages", K::Integer, 16, 2.0, 256.0, false, {}, 0, "rkl2: at most this many stages per step ((s^2 + s - 2) / 4 explicit steps)"},
      {"numerics.rkl2_max_cooling_K", K::Number, 100.0, 0.0, 1e4, true, {}, 0, "rkl2: a particle cools by at most this much per step [K]"},
      {"numerics.rkl2_front_cooling_K", K::Number, 25.0, 0.0, 1e4, true, {}, 0, "rkl2: ... and by at most this much where it cools across [solidus - 25 K, liquidus] [K]"},
      {"numerics.laser_step_fraction", K::Number, 0.5, 1e-3, 10.0, false, {}, 0, "largest beam travel per step, in units of p"},
      {"numerics.active_set", K::Boolean, true, {}, {}, false, {}, 0, "skip particles that are cold and have only cold neighbours"},
      {"numerics.active_threshold_K", K::Number, 1e-6, 0.0, 1e3, true, {}, 0, "a particle is cold while |T - initial_T| <= this [K]"},
      {"numerics.neighbour_mode", K::String, "auto", {}, {}, false, {"auto", "frozen", "moving"}, 0, "frozen: pairs and weights once (static geometry); moving: Verlet list; auto: frozen unless particles move"},
      {"numerics.verlet_skin_ratio", K::Number, 0.3, 0.0, 5.0, true, {}, 0, "Verlet skin / p (moving geometry)"},
      {"numerics.contact_distance_ratio", K::Number, 1.0, 0.0, 3.0, true, {}, 0, "particles of different grains (or grain and plate) conduct within this many p"},
      {"numerics.max_steps", K::Integer, 0, 0.0, {}, false, {}, 0, "stop after this many steps (0: no limit)"},
      {"numerics.radiation_rays", K::Integer, 32, 1.0, 1024.0, false, {}, 0, "rays per surface particle for the view factor to the chamber"},
      // [physics]
      {"physics.enable", K::StringList, json::array({"conduction", "phase_change", "radiation", "plate_sink", "kinetics"}), {}, {}, false,
       {/* "auto" and the module table's names: scene_schema() */}, 0,
       "effects to simulate; nothing else is built"},
      // [output]
      {"output.snapshots_s", K::NumberList, json::array({1e-3, 4e-3}), 0.0, 100.0, false, {}, 0, "HDF5 snapshot times [s]"},
      {"output.interval_s", K::Number, 1e-3, 0.0, 100.0, true, {}, 0, "energy-ledger check and log line every this much simulated time [s]"},
      {"output.fields", K::Boolean, true, {}, {}, false, {}, 0, "write fields.h5 + fields.xdmf at output.snapshots_s"},
  };
}

std::vector<SceneKey> composed_schema() {
  std::vector<SceneKey> schema = general_keys();
  for (auto& k : schema)
    if (k.key == "physics.enable") {
      k.choices = {"auto"};
      for (const auto& m : core::module_table())
        if (m.user_selectable) k.choices.emplace_back(m.name);
    }
  // Each module's groups go right after their anchor key; an anchor may be another module's key.
  std::vector<const core::ParameterGroup*> pending;
  for (const auto& m : core::module_table())
    for (const auto& g : m.parameters) pending.push_back(&g);
  while (!pending.empty()) {
    const std::size_t before = pending.size();
    for (auto it = pending.begin(); it != pending.end();) {
      const auto at = std::find_if(schema.begin(), schema.end(), [&](const SceneKey& k) { return k.key == (*it)->after; });
      if (at == schema.end()) {
        ++it;
        continue;
      }
      schema.insert(at + 1, (*it)->keys.begin(), (*it)->keys.end());
      it = pending.erase(it);
    }
    if (pending.size() == before)
      throw Error(fmt::format("scene schema: module keys placed after '{}', which no schema row has", pending.front()->after));
  }
  return schema;
}

}  // namespace

const std::vector<SceneKey>& scene_schema() {
  static const std::vector<SceneKey> schema = composed_schema();
  return schema;
}

const SceneKey* find_scene_key(std::string_view dotted) {
  for (const auto& k : scene_schema())
    if (k.key == dotted) return &k;
  return nullptr;
}

bool is_optional_table(std::string_view table) { return table == "powder"; }

std::string closest_scene_key(std::string_view unknown) {
  std::size_t best = std::numeric_limits<std::size_t>::max();
  std::string best_key;
  for (const auto& k : scene_schema()) {
    // Compare both the full dotted key and its last part, so "powr_W" finds "laser.power_W".
    const auto dot = k.key.find('.');
    const auto last = std::string_view(k.key).substr(dot + 1);
    const auto u_dot = unknown.find('.');
    const auto u_last = u_dot == std::string_view::npos ? unknown : unknown.substr(u_dot + 1);
    const std::size_t d = std::min(edit_distance(unknown, k.key), edit_distance(u_last, last) + 1);
    if (d < best) {
      best = d;
      best_key = k.key;
    }
  }
  const std::size_t limit = std::max<std::size_t>(3, unknown.size() / 3);
  return best <= limit ? best_key : std::string{};
}

}  // namespace lpbf::io
