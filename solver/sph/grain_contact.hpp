#pragma once
// The `grain_contact` module: unmelted grains and refrozen melt move as rigid clusters of their
// SPH particles, pushed by the melt (melt_flow's wall forces, inside its flow sub-steps) and
// colliding through the spring-dashpot law of solver/dem/contact_law between particles of
// different bodies; quiet bodies sleep, bodies that leave the domain are parked.
// Bodies, contacts, sub-cycling, sleeping and the step bound: docs/solver-internals.md.
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "solver/core/module.hpp"
#include "solver/dem/contact_law.hpp"
#include "solver/neighbors/cell_list.hpp"
#include "solver/sph/flow_region.hpp"

namespace lpbf::sph {

inline constexpr double kGrainReferenceSpeed_m_per_s = 1.0;   // automatic stiffness
inline constexpr double kGrainReferenceOverlap = 0.1;         // of p, at the reference speed
inline constexpr double kSleepSpeed_m_per_s = 1e-3;
inline constexpr int kSleepSteps = 10;
inline constexpr double kWakeOverlap = 1e-3;                  // of p
inline constexpr double kStepTravel = 1.0;                    // of p: awake bodies per thermal step

struct RigidBody {
  double mass_kg = 0.0;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();   // centre of mass [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d L = Eigen::Vector3d::Zero();   // angular momentum about the centre [kg m^2/s]
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d inertia_body_inv = Eigen::Matrix3d::Zero();
  std::vector<std::uint32_t> particles;
  std::vector<Eigen::Vector3d> offset_body;      // particle - centre, body frame
  double radius_m = 0.0;                         // largest offset (+ p/2)
  bool awake = false;
  int quiet_steps = 0;

  Eigen::Vector3d omega() const;
};

class GrainContactModule final : public core::Module, public FlowSolids {
 public:
  explicit GrainContactModule(core::SimulationState& s);
  double stable_dt_s(const core::SimulationState& s) const override;
  void after_update(core::SimulationState& s) override;
  nlohmann::json report() const override;
  void begin_flow(core::SimulationState& s) override;
  double advance_with_flow(core::SimulationState& s, FlowRegion& region, double dt_s) override;

  const std::vector<RigidBody>& bodies() const { return bodies_; }
  // Wake body `id` and give it velocity v (a grain thrown at the plate: tests, verification).
  void launch(core::SimulationState& s, std::int32_t id, const Eigen::Vector3d& v);
  const dem::ContactLaw& law() const { return law_; }

 private:
  struct Pair {
    std::uint32_t i, j;        // i: particle of body a (awake); j: of body b (any other solid)
    std::int32_t a, b;         // b < 0: the fixed substrate
    double overlap_m;
    Eigen::Vector3d normal;    // from j towards i
  };
  void rebuild_body(core::SimulationState& s, std::int32_t id);
  void apply_regroups(core::SimulationState& s);
  void wake(const core::SimulationState& s);
  void prepare(core::SimulationState& s);          // regroups, wake, contacts: the step's start
  void find_contacts(const core::SimulationState& s);
  double integrate(core::SimulationState& s, double span_s);   // sub-cycles; returns the travel [m]
  void measure_relative_speed(const core::SimulationState& s);
  void contact_loads(core::SimulationState& s, double dt);   // force_, torque_ at the current positions
  void kick(double half_dt);
  void sub_step(core::SimulationState& s, double dt);
  void place_particles(core::SimulationState& s, const RigidBody& b) const;
  bool park_departed(core::SimulationState& s);   // true: a body was parked (awake_ changed)
  double effective_mass(std::int32_t a, std::int32_t b) const;   // b < 0 or resting: a's mass

  dem::ContactLaw law_;
  double spacing_m_, skin_m_, h_m_, stiffness_N_per_m_ = 0.0, steps_per_contact_ = 0.0;
  // Contact search beyond the Verlet list: every particle at the step's start (for the resting
  // solids) and the awake bodies' particles now.
  neighbors::CellGrid resting_grid_, awake_grid_;
  bool resting_grid_valid_ = false;
  std::vector<std::uint32_t> awake_rows_;
  std::vector<double> awake_x_, awake_y_, awake_z_;
  Eigen::Vector3d gravity_;
  std::vector<RigidBody> bodies_;
  std::vector<std::int32_t> awake_;                          // ids of the bodies this step moves
  std::vector<std::uint8_t> moving_, touched_, resting_;     // per body: in awake_; a wall of the melt; in contact
  std::vector<Eigen::Vector3d> melt_force_, melt_torque_;    // per body, held over one flow sub-step
  std::vector<Pair> pairs_;
  std::unordered_map<std::uint64_t, dem::ContactHistory> history_, history_next_;
  std::unordered_map<std::uint64_t, int> per_body_pair_;     // overlapping pairs of each body pair
  std::vector<Eigen::Vector3d> force_, torque_;              // contact loads per body (sub-step)
  double v_max_ = 0.0;                                       // fastest awake body point, last step
  double v_rel_max_ = 0.0;                                   // fastest approach over candidate pairs, last step
  double next_dt_s_ = 0.0;                                   // DEM sub-step bound from the last one
  double contact_dt_s_ = 0.0;                                // t_c / steps_per_contact of this step's candidates
  double candidate_omega2_ = 0.0;                            // max n k / m* over candidate body pairs
  double since_search_m_ = 0.0;                              // awake bodies' travel since find_contacts
  double step_travel_m_ = 0.0;                               // ... since the thermal step's start
  bool flow_began_ = false;                                  // melt_flow moved the bodies this step
  // Statistics (summary "modules"."grain_contact").
  std::size_t sub_steps_ = 0, thermal_steps_with_motion_ = 0, max_awake_ = 0, max_pairs_ = 0, rebuilt_bodies_ = 0;
  std::size_t contact_searches_ = 0, fresh_searches_ = 0, departed_bodies_ = 0, departed_particles_ = 0;
  double max_overlap_rel_ = 0.0, max_speed_m_per_s_ = 0.0, dt_min_s_ = 0.0, max_step_travel_rel_ = 0.0;
};

std::unique_ptr<core::Module> make_grain_contact(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec grain_contact_module();

}  // namespace lpbf::sph
