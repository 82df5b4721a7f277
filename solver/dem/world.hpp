#pragma once
// The DEM system: rigid super-quadric grains on a build plate, optional side walls or periodic
// sides, kinematic boxes (recoater teeth), gravity; contacts by contact_geometry +
// contact_law; velocity-Verlet translation and angular-momentum rotation with unit
// quaternions (physics.md 9).
//
// Per step: half kick (v, L), drift (x; q by the rotation over dt at the midpoint angular
// velocity), forces, half kick. Broad phase: a Verlet list of bounding-sphere pairs built on
// a cell grid, rebuilt when a grain has moved half the skin. Pair forces are computed in
// parallel into per-pair slots and summed per grain in a fixed order, so a run is
// bit-identical for any thread count.
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "solver/dem/contact_geometry.hpp"
#include "solver/dem/contact_law.hpp"
#include "solver/dem/superquadric.hpp"
#include "solver/io/bed_file.hpp"

namespace lpbf::dem {

struct Axis {
  double lo = 0, hi = 0;
  bool periodic = false;  // else a wall at lo (normal +) and at hi (normal -) ...
  bool open = false;      // ... unless open: no walls (a cut-out bed, for its statistics)
  double length() const { return hi - lo; }
};

struct Domain {
  Axis x, y;
  double plate_z = 0;  // plate top; grains live above it
  Eigen::Vector3d gravity{0, 0, -9.81};
};

// A moving obstacle of infinite mass (a recoater tooth): axis-aligned, translating.
struct KinematicBox {
  Eigen::Vector3d lo, hi;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};

struct GrainInit {
  Superquadric shape;
  Eigen::Vector3d center;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  std::int64_t id = 0;
};

class World {
 public:
  World(const Domain& domain, const ContactLaw& law, double density_kg_per_m3);

  std::size_t add(const GrainInit& g);
  // Remove every grain for which drop(index) is true; contact histories follow the survivors.
  void remove_if(const std::function<bool(std::size_t)>& drop);

  // Largest stable step for the current grains: t_c(smallest effective mass) / steps_per_contact.
  double stable_time_step(double steps_per_contact) const;
  void set_time_step(double dt_s) { dt_ = dt_s; }
  double time_step() const { return dt_; }
  double time() const { return time_; }

  void step(int n = 1);
  // Contact forces for the current state without moving anything (overlaps, energies).
  void evaluate_contacts();

  // OpenMP is used from this many grains on. Below ~1000 a step takes tens of microseconds
  // and a fork/join (or, on a shared machine, a descheduled team member at a barrier) costs
  // more than it saves.
  void set_parallel_min_grains(std::size_t n) { parallel_min_grains_ = n; }

  std::size_t size() const { return x.size(); }
  double kinetic_energy() const;       // translational + rotational [J]
  double potential_energy() const;     // gravity, relative to the plate [J]
  double elastic_energy() const { return elastic_J_; }  // springs at the last force evaluation [J]
  double max_overlap_rel() const { return max_overlap_rel_; }  // last force evaluation
  const NarrowStats& narrow_stats() const { return narrow_; }
  std::uint64_t contact_evaluations() const { return contact_evals_; }  // grain-grain pairs touching-tested
  std::size_t neighbor_rebuilds() const { return rebuilds_; }
  const Domain& domain() const { return domain_; }
  const ContactLaw& law() const { return law_; }
  double density() const { return density_; }

  io::Bed to_bed() const;

  std::vector<KinematicBox> boxes;  // the caller sets them; step() translates them

  // Grain state (structure of arrays; read freely, write only between steps).
  std::vector<Eigen::Vector3d> x, v, L, omega;  // centre, velocity, angular momentum and velocity (world)
  std::vector<Eigen::Quaterniond> q;            // body -> world
  std::vector<Superquadric> shape;
  std::vector<double> mass, r_bound, r_eq;
  std::vector<Eigen::Vector3d> inertia;  // principal moments (body)
  std::vector<std::int64_t> id;
  std::vector<Eigen::Vector3d> force, torque;

 private:
  // A pair found apart by the narrow phase stays apart while its relative motion since that
  // solve (centre offset change plus the chord each grain's rotation sweeps at its bounding
  // radius) is below the separation bound: no solve needed until then.
  struct ApartBound {
    Eigen::Vector3d d0 = Eigen::Vector3d::Zero();  // c_j - c_i at the solve
    Eigen::Quaterniond qi0 = Eigen::Quaterniond::Identity(), qj0 = Eigen::Quaterniond::Identity();
    double gap = -1;  // < 0: no bound
  };
  struct PairState {
    std::int32_t i, j;
    ContactHistory history;
    NarrowState narrow;
    ApartBound apart;
  };
  struct PairOut {  // per-pair result of one force evaluation
    Eigen::Vector3d f_on_j, t_on_i, t_on_j;
    bool touching = false;
  };
  struct WallSlot {
    std::int32_t body = -1;  // 0 plate, 1..4 side walls, 5 + k box k
    ContactHistory history;
  };
  static constexpr int kWallSlots = 4;

  void compute_forces();
  void rebuild_neighbors();
  bool needs_rebuild() const;
  Eigen::Vector3d min_image(Eigen::Vector3d d) const;
  void wrap(Eigen::Vector3d& p) const;
  bool still_apart(const PairState& ps, const Eigen::Vector3d& d) const;
  void pair_force(PairState& ps, PairOut& out, NarrowStats& st, double& max_rel);
  void wall_forces(std::size_t i, NarrowStats& st, double& max_rel, double& elastic);
  bool parallel() const;

  Domain domain_;
  ContactLaw law_;
  double density_;
  double dt_ = 0, time_ = 0;
  double skin_ = 0;
  std::size_t parallel_min_grains_ = 1000;
  bool forces_valid_ = false, list_valid_ = false;
  std::vector<Eigen::Matrix3d> R_;
  std::vector<PairState> pairs_;
  std::vector<PairOut> pair_out_;
  std::vector<std::int32_t> involve_start_, involve_;  // CSR: signed pair refs per grain (+p+1 as i, -(p+1) as j)
  std::vector<Eigen::Vector3d> x_at_build_;
  std::vector<std::array<WallSlot, kWallSlots>> walls_;
  NarrowStats narrow_;
  std::uint64_t contact_evals_ = 0;
  std::size_t rebuilds_ = 0;
  double max_overlap_rel_ = 0, elastic_J_ = 0;
};

}  // namespace lpbf::dem
