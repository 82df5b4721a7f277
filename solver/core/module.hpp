#pragma once
// Physics modules: one effect, one .hpp/.cpp pair, one row in the module table
// (solver/run/module_table.cpp). A module declares the particle fields it reads or writes, the modules it
// needs, its stable time step for the current state and how it advances; the Simulation
// validates physics.enable against those needs, allocates the union of the fields, orders the
// modules (table order), times each and never builds what the scene did not ask for.
// A step crosses each module boundary once per stage (virtual call), never per particle.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <typeindex>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/core/active_set.hpp"
#include "solver/core/energy_ledger.hpp"
#include "solver/core/material.hpp"
#include "solver/core/particles.hpp"
#include "solver/core/run_config.hpp"
#include "solver/core/scene_key.hpp"
#include "solver/core/footprint.hpp"
#include "solver/neighbors/cell_list.hpp"

namespace lpbf::core {

struct EnthalpyUpdate;

// A particle that changed rigid body this step: it melted (to = kLiquidGrain) or froze onto a
// solid (from = kLiquidGrain). Written by melt_flow, read by grain_contact in the same step.
struct Regroup {
  std::uint32_t particle;
  std::int32_t from, to;
};

// Phase fractions a kinetics module publishes for summaries and snapshots (null: none).
struct PhaseFields {
  const double* beta = nullptr;
  const double* alpha_ms = nullptr;
  const double* alpha_wid = nullptr;
  const double* alpha_gb = nullptr;
};

// Objects one module publishes for others, by type (melt_flow its flow region, grain_contact the
// solids it moves), so the state names no module's types. Looked up once per step, not per particle.
class Published {
 public:
  template <class T>
  void set(T* object) { slots_[std::type_index(typeid(T))] = object; }
  template <class T>
  T* get() const {
    const auto it = slots_.find(std::type_index(typeid(T)));
    return it == slots_.end() ? nullptr : static_cast<T*>(it->second);
  }

 private:
  std::unordered_map<std::type_index, void*> slots_;
};

// Everything a module may read or change. Owned by the Simulation.
struct SimulationState {
  nlohmann::json scene;            // resolved scene
  RunConfig config;
  std::unique_ptr<Material> material;
  ParticleStore particles;
  ActiveSet active;
  EnergyLedger ledger;
  neighbors::Box box;              // neighbour-search box (periodic x, y with domain.sides = periodic)
  const neighbors::PairList* neighbours = nullptr;   // conduction's pairs (the active set dilates along them)
  double z_surface_m = 0.0;        // original top surface (plate top, or powder-layer top)
  double z_bottom_m = 0.0;         // bottom of the resolved plate (where the sink acts)
  core::Footprint footprint;    // the resolved domain (the box; open along periodic axes)
  std::size_t grains = 0;
  double t_end_s = 0.0;            // simulated time of the run (exposure + cool-down)
  double t_s = 0.0;                // start of the current step
  double dt_s = 0.0;               // the current step
  double min_rhoc_over_k = std::numeric_limits<double>::infinity();   // from the last enthalpy update
  std::vector<std::string> enabled; // physics modules that run (table order)
  PhaseFields phases;
  // Moving geometry (melt_flow, grain_contact): modules that move particles bump the version so
  // position-indexed structures (the laser's column hash) know to refresh.
  std::uint64_t geometry_version = 0;
  Published published;                     // melt_flow's sph::FlowRegion, grain_contact's sph::FlowSolids
  std::vector<Regroup> regrouped;          // this step's membership changes
  bool is_enabled(std::string_view name) const;
};

class Module {
 public:
  virtual ~Module() = default;
  // Largest stable step for the current state [s].
  virtual double stable_dt_s(const SimulationState&) const { return std::numeric_limits<double>::infinity(); }
  // Particles the module acts on in the initial state (where it is not zero at T_initial) join the active set.
  virtual void seed_active(SimulationState&) {}
  // Source stage: add heating power [W] to particles.power_W for the active rows and book its
  // energy (power x dt_s) in the ledger.
  virtual void add_power(SimulationState&) {}
  // Enthalpy stage: a module that integrates it itself (super-time-stepped conduction) does so
  // for the active rows over dt_s, fills `u` and returns true; otherwise the explicit update runs.
  virtual bool advance_enthalpy(SimulationState&, EnthalpyUpdate& /*u*/) { return false; }
  // State stage, after the enthalpy update (T_prev_K -> T_K over dt_s) of the active rows.
  virtual void after_update(SimulationState&) {}
  // Bring deferred per-particle state up to the current time (before snapshots and the summary).
  virtual void synchronise(SimulationState&) {}
  // Module-specific entries for summary.json (under "modules"."<name>").
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
  // Data-contract keys the module owns outside "modules" (melt_flow: melt_pool.keyhole_depth_m).
  virtual void contribute(nlohmann::json& /*summary*/) const {}
};

// Scene keys a module owns, placed in the scene schema right after the key `after` (a general
// key or another module's), so the schema's order -- the results view's column order -- is fixed.
struct ParameterGroup {
  std::string_view after;
  std::vector<SceneKey> keys;
};

// What a module keeps per particle beyond the core fields it lists, for the up-front estimate.
struct ModuleMemory {
  std::size_t bytes_per_particle = 0;
  std::size_t neighbours_per_particle = 0;   // rows of a neighbour list it builds (0: none)
};

struct ModuleSpec {
  std::string_view name;
  std::string_view role;                  // one line: what it simulates
  std::vector<Field> fields;              // core per-particle fields it reads or writes
  std::vector<std::string_view> needs;    // modules that must be enabled with it
  bool user_selectable = true;            // false: built implicitly (the laser source)
  std::string_view implicit_with;         // built whenever this module is enabled
  bool moves_particles = false;
  std::unique_ptr<Module> (*make)(SimulationState&) = nullptr;   // nullptr: not in this build
  // A whole-case model (no particles, no time loop) returns the case's summary.json from the
  // resolved scene; it runs alone (rung 0, "analytic"). Rows with neither make nor solve_case
  // are not in this build.
  nlohmann::json (*solve_case)(const nlohmann::json& resolved_scene) = nullptr;
  std::vector<ParameterGroup> parameters;                                  // keys it owns
  ModuleMemory (*memory)(const RunConfig&, bool geometry_moves) = nullptr;  // nullptr: nothing of its own
  bool evaporates = false;   // removes what boils off itself: the enthalpy cap only guards (1.5 T_b)
};

// The one table, in stepping order.
const std::vector<ModuleSpec>& module_table();
const ModuleSpec* find_module(std::string_view name);

// Do particles move in this run (numerics.neighbour_mode, or an enabled module that moves them)?
bool geometry_moves(const SimulationState& s);
// Throws lpbf::Error naming domain.plate_graded_depth_m when the scene grades the plate and its
// particles move: the graded pair form is built once, on the frozen path. Needs only the scene,
// the config and the enabled modules, so a Simulation refuses such a scene before it rains a bed.
void require_frozen_geometry_for_grading(const SimulationState& s);

// physics.enable -> the module rows to build, in table order, implicit ones included.
// "auto" derives the set from the scene; `note` receives what it chose and why.
// Throws lpbf::Error for unknown or unavailable modules and unmet needs.
std::vector<const ModuleSpec*> resolve_modules(const std::vector<std::string>& enable, const nlohmann::json& scene,
                                               std::string* note = nullptr);

// The whole-case model a resolved scene asks for (physics.enable = ["analytic"]), or nullptr
// when the scene runs the particle time loop. Validates physics.enable like resolve_modules.
const ModuleSpec* whole_case_model(const nlohmann::json& resolved_scene);

}  // namespace lpbf::core
