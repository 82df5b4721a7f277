#pragma once
// The `melt_flow` module: liquid and mushy particles flow by weakly compressible SPH (wcsph.hpp),
// sub-cycled over each thermal step on a compact region of the melt and the solids within reach;
// particles join and leave rigid bodies as they melt and freeze (SimulationState::regrouped),
// melt that leaves the domain is parked, and the colour gradient is published for recoil.
// Membership, multi-rate stepping and the step bound: docs/solver-internals.md.
#include <memory>
#include <vector>

#include "solver/core/module.hpp"
#include "solver/metrics/vapour_depression.hpp"
#include "solver/sph/flow_pairs.hpp"
#include "solver/sph/flow_region.hpp"
#include "solver/sph/viscosity.hpp"

namespace lpbf::sph {

class MeltFlowModule final : public core::Module {
 public:
  explicit MeltFlowModule(core::SimulationState& s);
  double stable_dt_s(const core::SimulationState& s) const override;
  void after_update(core::SimulationState& s) override;
  nlohmann::json report() const override;
  void contribute(nlohmann::json& summary) const override;   // melt_pool.keyhole_depth_m

  const FlowRegion& region() const { return region_; }
  const Viscosity& viscosity() const { return viscosity_; }
  std::size_t fluid_particles() const { return fluid_.size(); }

 private:
  void update_membership(core::SimulationState& s);
  void park_departed(core::SimulationState& s);
  std::int32_t body_to_join(const core::SimulationState& s, std::uint32_t particle) const;
  void build_region(core::SimulationState& s);
  void load_rows(const core::SimulationState& s);   // the block's rows from the store
  void gather_walls(core::SimulationState& s);
  void scatter(core::SimulationState& s);
  void sub_cycle(core::SimulationState& s);
  void measure_surface(const core::SimulationState& s);

  Viscosity viscosity_;
  FlowRegion region_;
  double skin_m_;
  bool wall_forces_;                       // grain_contact moves grains: they need the melt's forces
  std::vector<double> density_;            // melt_flow.density [kg/m^3] (fluid; rho_0 elsewhere)
  std::vector<std::uint32_t> fluid_;       // flowing particles
  std::vector<std::int32_t> row_of_;       // particle -> region row, -1 outside
  std::vector<double> volume_scratch_;     // fluid rows' m / rho for the surface measurement
  // numerics.flow_region_updates: the region kept up to date (incremental) or built afresh.
  bool incremental_;
  RegionUpdates updates_;
  RegionRebuild rebuild_;
  metrics::DepressionTrack depression_;
  bool region_valid_ = false;
  double displacement_bound_m_ = 0.0;      // since the last pair build (fluid and walls)
  std::int32_t next_body_ = 0;
  double v_max_seen_ = 0.0, v_step_bound_ = 0.0, density_error_max_ = 0.0;   // v_step_bound: stable_dt_s
  // Statistics (summary "modules"."melt_flow").
  std::size_t region_rows_searched_ = 0;   // rows whose pairs were searched (a rebuild: every row)
  std::size_t sub_steps_ = 0, thermal_steps_with_flow_ = 0, region_builds_ = 0, melted_ = 0, frozen_ = 0,
              new_bodies_ = 0, max_fluid_ = 0, max_rows_ = 0, departed_count_ = 0, density_limited_ = 0,
              density_limited_low_ = 0, max_at_density_band_ = 0;
  double flow_time_s_ = 0.0, dt_min_s_ = 0.0, dt_max_s_ = 0.0;
};

std::unique_ptr<core::Module> make_melt_flow(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec melt_flow_module();

}  // namespace lpbf::sph
