#pragma once
// One case: a resolved scene -> particles, the enabled modules, the time loop, summary.json.
//
// Step (explicit, dt = the smallest stable step any enabled module reports):
//   1. sources in table order add power [W] to the active particles and book it
//      (laser, conduction, radiation, plate_sink);
//   2. enthalpy update of the active particles: H += dt P / m, boiling cap, T(H), k(T), rho(T);
//   3. state modules (phase_change, kinetics) see T_prev -> T;
//   4. metrics (thermal histories, melt-pool length) record the step;
//   5. particles whose T left the reference band join the active set with their neighbours.
// Every output interval the energy ledger is closed; a non-finite temperature stops the run
// as "diverged".
// A case whose step bounds before the first step already mean more than kMaxEstimatedSteps
// steps is refused by the constructor (unless numerics.max_steps bounds it): it would not end.
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/core/module.hpp"

namespace lpbf::metrics {
class ThermalHistory;
class PoolLengthTracker;
struct ParticleGeometry;
}  // namespace lpbf::metrics
namespace lpbf::io {
class SnapshotWriter;
}

namespace lpbf::core {

struct Progress {
  double t_s, t_end_s, dt_s, wall_s;
  std::size_t steps, active;
  double balance_error_rel;
  bool interval;   // an output interval just closed (ledger checked)
  const std::map<std::string, std::size_t>* steps_limited_by = nullptr;   // so far, per module
};

struct RunOptions {
  std::filesystem::path out_dir;                     // empty: write no files
  std::function<void(const Progress&)> on_progress;  // called after every step
};

inline constexpr double kMaxEstimatedSteps = 1e9;

class Simulation {
 public:
  // `base_dir`: where relative paths of the scene are resolved (the scene file's folder).
  explicit Simulation(nlohmann::json resolved_scene, const std::filesystem::path& base_dir = ".");
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Run to the end of the scene (or numerics.max_steps, or divergence); returns summary.json.
  nlohmann::json run(const RunOptions& options = {});
  // One step; false if it diverged (non-finite temperature).
  bool step();
  bool finished() const;
  // Bring modules' deferred state (event-driven kinetics) up to the current time.
  void synchronise();
  nlohmann::json summary() const;

  SimulationState& state() { return *state_; }
  const SimulationState& state() const { return *state_; }
  Module* module(std::string_view name) const;
  const std::vector<std::string>& modules_built() const { return built_; }
  const std::map<std::string, double>& seconds() const { return seconds_; }
  std::size_t steps() const { return steps_; }
  const std::string& auto_note() const { return auto_note_; }

 private:
  template <class F>
  void timed(const std::string& key, F&& f);
  void close_interval();
  void refuse_endless_case(double exposure_s);
  void write_snapshot(double t_s);
  // Positions, volumes and neighbour pairs the melt-pool extents read (solver/metrics/level_crossing.hpp).
  metrics::ParticleGeometry metric_geometry() const;

  std::unique_ptr<SimulationState> state_;
  std::vector<std::unique_ptr<Module>> modules_;
  std::vector<std::string> built_;
  std::map<std::string, double> seconds_;
  std::string auto_note_;
  nlohmann::json bed_provenance_;   // summary provenance.bed (null without [powder])
  std::unique_ptr<metrics::ThermalHistory> history_;
  std::unique_ptr<metrics::PoolLengthTracker> pool_length_;
  // Without conduction (no module publishes pairs): the frozen geometry's pairs, built once.
  std::unique_ptr<neighbors::PairList> own_pairs_;
  std::unique_ptr<io::SnapshotWriter> snapshots_;
  std::size_t next_snapshot_ = 0;
  std::size_t steps_ = 0;
  bool moving_geometry_ = false;   // particles move: their volumes follow rho(T)
  double next_interval_s_ = 0.0;
  double dt_min_s_ = 0.0, dt_max_s_ = 0.0, dt_sum_s_ = 0.0;
  std::map<std::string, std::size_t> dt_limited_by_;
  std::string status_ = "ok", reason_;
  double max_balance_error_ = 0.0;
  double max_T_K_ = 0.0;
  std::chrono::steady_clock::time_point start_;
  double setup_wall_s_ = 0.0;
};

}  // namespace lpbf::core
