// What the module table means: lookup, physics.enable -> the modules to build, and whether
// particles move. The table itself (which modules this build has) is solver/run/module_table.cpp.
#include <algorithm>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/core/lattice.hpp"
#include "solver/core/module.hpp"

namespace lpbf::core {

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

void require_frozen_geometry_for_grading(const SimulationState& s) {
  if (!geometry_moves(s)) return;
  const PlateLayout layout = plate_layout(s.scene, s.config);
  if (!layout.graded()) return;
  throw Error(fmt::format("scene: domain.plate_graded_depth_m = {:g} m needs frozen geometry (no melt_flow or "
                          "grain_contact, numerics.neighbour_mode != \"moving\"): the graded pair form is built once; "
                          "set domain.plate_graded_depth_m = 0 for this scene",
                          layout.graded_depth_m()));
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
