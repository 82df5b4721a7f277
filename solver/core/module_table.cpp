// THE module table: every effect a scene can enable, in stepping order. Adding an effect is
// adding its .hpp/.cpp pair and one row here.
#include <algorithm>

#include <fmt/core.h>

#include "solver/core/error.hpp"
#include "solver/core/module.hpp"
#include "solver/metrics/analytic_case.hpp"
#include "solver/sph/conduction.hpp"
#include "solver/sph/grain_contact.hpp"
#include "solver/sph/kinetics_coupling.hpp"
#include "solver/sph/laser_heating.hpp"
#include "solver/sph/melt_flow.hpp"
#include "solver/sph/phase_change.hpp"
#include "solver/sph/plate_sink.hpp"
#include "solver/sph/radiation.hpp"
#include "solver/sph/recoil.hpp"

namespace lpbf::core {

using F = Field;

const std::vector<ModuleSpec>& module_table() {
  static const std::vector<ModuleSpec> table = {
      {"laser", "ray-traced Gaussian beam along the scan path (heat source)", {F::power, F::temperature}, {}, false,
       "conduction", false, &sph::make_laser_heating},
      {"conduction", "Cleary-Monaghan SPH heat conduction, contact conduction between grains",
       {F::enthalpy, F::temperature, F::temperature_prev, F::conductivity, F::volume, F::power}, {}, true, "", false,
       &sph::make_conduction},
      {"radiation", "grey-body loss of chamber-facing surface particles", {F::temperature, F::power}, {"conduction"}, true,
       "", false, &sph::make_radiation},
      {"plate_sink", "semi-infinite build plate below the resolved part (Duhamel)", {F::temperature, F::power},
       {"conduction"}, true, "", false, &sph::make_plate_sink},
      {"phase_change", "latent heat over the mushy zone, liquid fraction", {F::temperature, F::liquid_fraction},
       {"conduction"}, true, "", false, &sph::make_phase_change},
      {"kinetics", "Ti-6Al-4V phase fractions from each particle's temperature history",
       {F::temperature, F::temperature_prev}, {"conduction"}, true, "", false, &sph::make_kinetics},
      {"melt_flow", "weakly compressible SPH flow of the melt (sub-cycled where liquid)", {F::velocity, F::force},
       {"conduction", "phase_change"}, true, "", true, &sph::make_melt_flow},
      {"recoil", "Clausius-Clapeyron recoil pressure and Hertz-Knudsen evaporation on the liquid surface",
       {F::temperature, F::power, F::force}, {"melt_flow"}, true, "", true, &sph::make_recoil},
      {"grain_contact", "rigid grains moved by the melt, spring-dashpot contacts between their particles",
       {F::velocity, F::force}, {"melt_flow"}, true, "", true, &sph::make_grain_contact},
      {"analytic", "Eagar-Tsai moving Gaussian source on a semi-infinite body", {}, {}, true, "", false, nullptr,
       &metrics::solve_analytic},
  };
  return table;
}

const ModuleSpec* find_module(std::string_view name) {
  for (const auto& m : module_table())
    if (m.name == name) return &m;
  return nullptr;
}

bool geometry_moves(const SimulationState& s) {
  if (s.config.neighbour_mode != NeighbourMode::automatic) return s.config.neighbour_mode == NeighbourMode::moving;
  for (const auto& name : s.enabled)
    if (const auto* spec = find_module(name); spec && spec->moves_particles) return true;
  return false;
}

bool SimulationState::is_enabled(std::string_view name) const {
  return std::find(enabled.begin(), enabled.end(), name) != enabled.end();
}

std::vector<const ModuleSpec*> resolve_modules(const std::vector<std::string>& enable, const nlohmann::json& scene,
                                               std::string* note) {
  std::vector<std::string> names = enable;
  if (std::find(names.begin(), names.end(), "auto") != names.end()) {
    if (names.size() > 1) throw Error("scene: physics.enable = \"auto\" cannot be combined with other modules");
    // What this build can run for a thermal scene: heat, melting, losses and microstructure.
    names = {"conduction", "phase_change", "radiation"};
    std::string why = "auto: conduction, phase_change, radiation (every scene is heated by its laser)";
    if (scene.at("domain").at("plate_bottom").get<std::string>() != "adiabatic") {
      names.push_back("plate_sink");
      why += "; plate_sink (domain.plate_bottom = " + scene.at("domain").at("plate_bottom").get<std::string>() + ")";
    } else {
      why += "; no plate_sink (domain.plate_bottom = adiabatic)";
    }
    if (find_module("kinetics")->make) {
      names.push_back("kinetics");
      why += "; kinetics (phase fractions are part of every summary)";
    }
    why += "; no melt_flow, recoil or grain_contact (they are opt-in: list them in physics.enable)";
    if (note) *note = why;
  }
  std::vector<const ModuleSpec*> out;
  for (const auto& n : names) {
    const ModuleSpec* m = find_module(n);
    if (!m || !m->user_selectable)
      throw Error(fmt::format("scene: physics.enable: unknown module \"{}\"", n));
  }
  for (const auto& n : names)
    if (find_module(n)->solve_case && names.size() > 1)
      throw Error(fmt::format("scene: physics.enable: \"{}\" ({}) is a whole-case model that builds no particles; it "
                              "cannot be combined with other modules: use [\"{}\"] alone",
                              n, find_module(n)->role, n));
  for (const auto& n : names)
    for (auto need : find_module(n)->needs)
      if (std::find(names.begin(), names.end(), need) == names.end())
        throw Error(fmt::format("scene: physics.enable: \"{}\" needs \"{}\" (enable it too, or remove \"{}\")", n, need, n));
  for (const auto& n : names)
    if (const ModuleSpec* m = find_module(n); !m->make && !m->solve_case)
      throw Error(fmt::format("scene: physics.enable: module \"{}\" ({}) is not available in this build of lpbf", n,
                              m->role));
  if (names.empty()) throw Error("scene: physics.enable is empty: nothing to simulate");
  for (const auto& m : module_table()) {
    const bool asked = std::find(names.begin(), names.end(), m.name) != names.end();
    const bool implied = !m.implicit_with.empty() &&
                         std::find(names.begin(), names.end(), m.implicit_with) != names.end();
    if (asked || implied) out.push_back(&m);
  }
  return out;
}

const ModuleSpec* whole_case_model(const nlohmann::json& scene) {
  const auto specs = resolve_modules(scene.at("physics").at("enable").get<std::vector<std::string>>(), scene);
  return specs.size() == 1 && specs.front()->solve_case ? specs.front() : nullptr;
}

}  // namespace lpbf::core
