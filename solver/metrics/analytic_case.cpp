#include "solver/metrics/analytic_case.hpp"

#include "solver/core/module.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "lpbf_version.hpp"
#include "solver/base/error.hpp"
#include "solver/core/material.hpp"
#include "solver/io/scene.hpp"
#include "solver/base/sha256.hpp"
#include "solver/laser/scan_path.hpp"

namespace lpbf::metrics {

using nlohmann::json;

namespace {

// Mean of k over [T0, T1]: two-point Gauss on 64 panels of each piece between the branch point
// (the beta transus, where the preset's k jumps), so no node sits on the jump and each linear
// piece is integrated exactly.
double mean_conductivity(const core::Material& m, double T0, double T1) {
  std::vector<double> breaks = {T0};
  if (const double Tb = m.spec().beta_transus_K; Tb > T0 && Tb < T1) breaks.push_back(Tb);
  breaks.push_back(T1);
  const double g = 0.5 / std::sqrt(3.0);
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const int panels = 64;
    const double w = (breaks[i + 1] - breaks[i]) / panels;
    for (int j = 0; j < panels; ++j) {
      const double c = breaks[i] + (j + 0.5) * w;
      sum += 0.5 * w * (m.k(c - g * w) + m.k(c + g * w));
    }
  }
  return sum / (T1 - T0);
}

}  // namespace

EagarTsaiInputs analytic_inputs(const json& s) {
  const core::MaterialSpec spec = core::MaterialSpec::from_scene(s);
  const core::Material material(spec, /*latent_heat=*/false);   // Eagar-Tsai carries no latent heat
  const double T0 = s.at("numerics").at("initial_T_K").get<double>();
  const double Ts = spec.solidus_K;
  if (!(Ts > T0))
    throw Error(fmt::format("scene: analytic rung: numerics.initial_T_K = {} must be below material.solidus_K = {}", T0, Ts));
  EagarTsaiInputs in;
  in.absorbed_power_W = spec.absorptivity * s.at("laser").at("power_W").get<double>();
  in.speed_m_per_s = s.at("laser").at("speed_m_per_s").get<double>();
  in.beam_radius_m = 0.5 * s.at("laser").at("spot_diameter_m").get<double>();
  in.ambient_T_K = T0;
  // Effective constants of the temperature-dependent preset over the heating to the solidus:
  // the mean k, and rho(T0) (mass is conserved, so the cold density counts the material) times
  // the mean c_p, which makes the energy needed to bring a volume to the solidus exact.
  in.conductivity_W_per_mK = mean_conductivity(material, T0, Ts);
  in.volumetric_heat_J_per_m3K = material.rho(T0) * (material.H(Ts) - material.H(T0)) / (Ts - T0);
  return in;
}

json solve_analytic(const json& s) {
  const auto start = std::chrono::steady_clock::now();
  const EagarTsaiInputs in = analytic_inputs(s);
  const EagarTsai model(in);
  const laser::ScanPath path = laser::ScanPath::from_scene(s);
  const core::MaterialSpec spec = core::MaterialSpec::from_scene(s);

  ThermalThresholds th;
  th.solidus_K = spec.solidus_K;
  th.beta_transus_K = spec.beta_transus_K;
  MeltPoolOptions mo;   // the body's surface is where the beam meets it
  if (s.contains("powder")) mo.layer_thickness_m = s["powder"]["layer_thickness_m"].get<double>();

  json j = {{"status", "ok"}};
  const json blocks = model.summary(th, path.length_m(), mo);
  j["melt_pool"] = blocks["melt_pool"];
  j["cooling_rate_K_per_s"] = blocks["cooling_rate_K_per_s"];
  j["phases"] = nullptr;   // no thermal history per material point, no kinetics: not computed
  // The model keeps every absorbed joule in the semi-infinite body: it has no radiation, no
  // evaporation and no plate below it, so those terms are zero by construction, not estimates.
  const double absorbed_J = in.absorbed_power_W * path.end_s();
  j["energy"] = {{"laser_absorbed_J", absorbed_J}, {"stored_J", absorbed_J}, {"radiated_J", 0.0},
                 {"plate_J", 0.0},                 {"evaporated_J", 0.0},   {"balance_error_rel", 0.0},
                 {"definition", "analytic: a semi-infinite body without surface losses keeps all absorbed energy "
                                "(laser_absorbed_J = A P x exposure time); the loss terms are zero in the model"}};
  j["counts"] = {{"grains", 0}, {"particles", 0}, {"steps", 0}};
  j["physics"] = json::array({"analytic"});
  j["max_T_K"] = j["melt_pool"]["max_T_K"];
  j["fields"] = json::object();   // no particle field is allocated

  std::vector<std::string> notes = {
      "quasi-steady Eagar-Tsai field of a Gaussian surface source on a semi-infinite body with constant k and rho c",
      "no latent heat and no evaporation cap: max_T_K may exceed material.boiling_K",
      "no radiation, no plate sink: domain.size_m, domain.plate_thickness_m and numerics.* do not enter",
      "phases are null: the analytic rung runs no kinetics",
      "melt_pool.keyhole_depth_m is absent: no melt flow or recoil"};
  if (path.segments().size() > 1)
    notes.push_back(fmt::format("the scan path has {} legs: each is treated as an infinitely long straight track "
                                "(corners, reheating by neighbouring legs and start/stop transients are not modelled)",
                                path.segments().size()));
  if (s.contains("powder"))
    notes.push_back("the powder layer is treated as dense material of the same properties");
  const bool pinned = spec.conductivity_W_per_mK && spec.density_kg_per_m3 && spec.specific_heat_J_per_kgK;
  j["modules"] = {{"analytic",
                   {{"model", "Eagar & Tsai 1983 (Welding J. 62, 346); w -> 0 limit Rosenthal 1946"},
                    {"absorbed_power_W", in.absorbed_power_W},
                    {"speed_m_per_s", in.speed_m_per_s},
                    {"beam_radius_m", in.beam_radius_m},
                    {"conductivity_W_per_mK", in.conductivity_W_per_mK},
                    {"volumetric_heat_J_per_m3K", in.volumetric_heat_J_per_m3K},
                    {"ambient_T_K", in.ambient_T_K},
                    {"track_length_m", path.length_m()},
                    {"properties", pinned ? "pinned material values"
                                          : fmt::format("effective over [{:g} K, solidus {:g} K]: mean k; rho(T0) x "
                                                        "(H(solidus) - H(T0)) / (solidus - T0)",
                                                        in.ambient_T_K, spec.solidus_K)},
                    {"assumptions", notes}}}};
  const auto seed = s.contains("powder") ? json(s["powder"]["seed"]) : json(nullptr);
  j["provenance"] = {{"solver_version", kGitDescribe},
                     {"lpbf_version", kVersion},
                     {"scene_hash", sha256_hex(io::canonical_dump(s))},
                     {"seed", seed}};
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  j["timing"] = {{"wall_s", wall_s}, {"setup_s", 0.0}, {"per_module_s", {{"analytic", wall_s}}}};
  return j;
}

core::ModuleSpec analytic_module() {
  core::ModuleSpec m{
      "analytic",     "Eagar-Tsai moving Gaussian source on a semi-infinite body", {}, {}, true, "", false, nullptr,
      &solve_analytic};
  return m;
}

}  // namespace lpbf::metrics
