#pragma once
// The `melt_flow` module: liquid and mushy particles flow by weakly compressible SPH
// (wcsph.hpp: continuity density, Tait EOS, delta-SPH, Morris viscosity with mu(T) from
// viscosity.hpp, gravity, no-slip solids); solid particles never flow.
//
// Membership (reference paper 2.2.2): a particle flows from the moment it passes the solidus
// (liquid fraction > 0) and leaves its grain (grain_id = kLiquidGrain, velocity kept); below
// the solidus it freezes in place and joins the solid body of its nearest solid neighbour
// within the kernel support (the substrate kPlateGrain or a grain; ties go to the substrate, then
// the lower id); with none in reach it starts a new body (a new grain id). Changes are listed in
// SimulationState::regrouped for grain_contact. A frozen particle keeps its velocity only when it
// joins a grain that grain_contact moves (which takes its momentum); otherwise it stops.
//
// Multi-rate: after each thermal step's enthalpy update the flow is sub-cycled over that step
// (kick-drift-kick, each sub-step at the bound of wcsph.hpp over the fluid rows only), on a
// compact region: the fluid particles and the solids within the support plus skin of one of
// them. The region and its Verlet pairs are rebuilt only when a particle melts or freezes or
// the accumulated displacement of fluid or walls exceeds half the skin
// (numerics.verlet_skin_ratio p); no fluid, no work. With grain_contact the grains move inside
// the same sub-steps (flow_region.hpp FlowSolids): after each drift they advance under the
// walls' SPH forces and their contacts, and their wall rows follow. The thermal step is limited
// so that no two region neighbours move more than p relative to each other in one (conduction
// and the laser see the geometry once per thermal step; a droplet in flight moves rigidly and
// does not hold the step; grain_contact's bound on its contact pairs is the same), and no
// particle under the held recoil force moves more than p/2.
//
// Melt that leaves the resolved domain (outside core::Footprint by more than the kernel
// support: thrown over a truncated side or fallen below the plate) has left the part: it stops
// flowing and is parked where it is (core::kDepartedGrain: no wall, no contact; its heat stays in
// the ledger, the melt-pool metrics already count it as ejected). Left to fly, such droplets set the flow's and
// the thermal step's speed bound and starved a 260 W keyhole run of progress.
//
// At the end of every thermal step with melt the colour gradient of the fluid rows is published
// with the region (recoil's surface) and the vapour-depression depth sampled from it
// (metrics/vapour_depression.hpp; summary melt_pool.keyhole_depth_m).
//
// Tait reference density: rho_0 = material rho(numerics.initial_T_K), the density every particle
// was laid out with (its mass / lattice volume), so a solid that melts starts at rest
// pressure; thermal expansion does not drive the flow (buoyancy is negligible at these scales).
#include <memory>
#include <vector>

#include "solver/core/module.hpp"
#include "solver/metrics/vapour_depression.hpp"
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
  std::vector<std::uint8_t> mark_;         // scratch for the wall search
  std::vector<double> volume_scratch_;     // fluid rows' m / rho for the surface measurement
  neighbors::CellGrid grid_, block_grid_;
  metrics::DepressionTrack depression_;
  bool region_valid_ = false;
  double displacement_bound_m_ = 0.0;      // since the last pair build (fluid and walls)
  std::int32_t next_body_ = 0;
  double v_max_seen_ = 0.0, v_step_bound_ = 0.0, density_error_max_ = 0.0;   // v_step_bound: stable_dt_s
  // Statistics (summary "modules"."melt_flow").
  std::size_t sub_steps_ = 0, thermal_steps_with_flow_ = 0, region_builds_ = 0, melted_ = 0, frozen_ = 0,
              new_bodies_ = 0, max_fluid_ = 0, max_rows_ = 0, departed_count_ = 0, density_limited_ = 0,
              density_limited_low_ = 0, max_at_density_band_ = 0;
  double flow_time_s_ = 0.0, dt_min_s_ = 0.0, dt_max_s_ = 0.0;
};

std::unique_ptr<core::Module> make_melt_flow(core::SimulationState& s);

}  // namespace lpbf::sph
