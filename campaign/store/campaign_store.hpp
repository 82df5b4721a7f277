#pragma once
// The one writer of a results database: campaigns and their batches, the queue the manager
// reads back from them, attempts, beds, run heartbeats, calibration records and fitted
// surrogate models. Every INSERT/UPDATE of the engine is here; callers group calls into
// transactions (BEGIN IMMEDIATE) with transaction().
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/executor.hpp"
#include "campaign/plan.hpp"
#include "campaign/store/attempt_status.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign {

// One `design` row (a batch of a campaign) and its factors.
struct BatchRecord {
  const Design* design = nullptr;
  int batch = 0;
  std::string design_path;               // where the design came from ("" for one built in memory)
  std::string design_toml;               // its text (Design::to_toml() for one built in memory)
  std::string fingerprint;
  int generated = 0;                     // points the sampler generated
  std::uint64_t sobol_offset = 0;
  std::vector<std::string> solver_command;
  std::string solver_identity;
};

// Everything an attempt row records when it is opened: `running` before its process exists,
// or already finished (a case whose bed could not be built).
struct AttemptStart {
  std::string case_id;
  int attempt_no = 0;                    // next_attempt_no(case_id)
  std::int64_t campaign_id = 0;
  AttemptStatus status = AttemptStatus::Running;
  std::optional<std::string> reason;     // finished attempts only
  std::string workdir, host;
  int threads = 0;
  std::vector<std::string> command;      // what runs (or would have run)
  std::string solver_version, solver_binary_sha256, scene_sha256;
  std::optional<std::int64_t> seed;      // the scene's powder seed
};

struct RunningAttempt {                  // left `running` by a manager that died
  std::int64_t attempt_id = 0;
  std::string case_id, workdir, host;
  pid_t pid = 0;
  unsigned long long pid_start_ticks = 0;
};

struct QueueEntry {                      // a case of the campaign, first point first
  std::string case_id, bed_id;           // bed_id "" without a generated bed
  nlohmann::json scene, values;          // resolved scene; values of its first point
  bool finished = false;                 // has a result
  int failures = 0;                      // attempts that failed, crashed, timed out or went non-finite
};

struct CalibrationStart {
  std::string name, calibration_path, calibration_toml, data_path, data_sha256, mode, algorithm;
};

struct SurrogateRecord {
  std::int64_t campaign_id = 0;          // 0: trained outside a campaign
  std::string kind, inputs_json, response, training_sha256;
  std::int64_t training_points = 0;
  std::string hyper_json;
  nlohmann::json cross_validation;       // {"folds", "rmse", "relative_rmse", ...} or null
  std::string model_json, created_utc;
};

class CampaignStore {
 public:
  // Opens (creating, migrating) the database at `path`; kInMemory gives a private one.
  explicit CampaignStore(const std::string& path);
  ~CampaignStore();
  CampaignStore(const CampaignStore&) = delete;
  CampaignStore& operator=(const CampaignStore&) = delete;

  const std::string& path() const { return path_; }
  Transaction transaction() { return Transaction(*db_); }
  // Reads through this connection: sees what this store wrote, even uncommitted or in memory.
  ResultsReader reader() { return ResultsReader(*db_); }

  // campaigns and batches
  std::int64_t register_batch(const BatchRecord& b, const std::vector<PlannedCase>& planned);  // the campaign id
  std::int64_t campaign_id(const std::string& name);  // of a registered campaign
  std::vector<QueueEntry> queue(std::int64_t campaign_id);

  // recovery after a manager that died
  std::vector<RunningAttempt> running_attempts();
  void forget_running_beds();
  std::vector<std::string> close_dead_runs();  // "pid P on H, last heartbeat T" of each

  // beds
  std::optional<std::pair<std::string, std::string>> built_bed(const std::string& bed_id);  // path, sha256
  void begin_bed(const std::string& bed_id, const std::string& inputs_json, const std::string& workdir);
  void record_bed(const Outcome& o);

  // attempts
  int next_attempt_no(const std::string& case_id);
  std::int64_t begin_attempt(const AttemptStart& a);  // the attempt id
  void record_started(const Started& s);
  void record_attempt(const Outcome& o);  // the attempt row, and its result and artifacts if it has one

  // manager runs
  std::int64_t begin_run(std::int64_t campaign_id, int jobs, int mpi_ranks);
  void heartbeat(std::int64_t run_id);
  void finish_run(std::int64_t run_id, const std::string& outcome);
  void checkpoint();  // fold the -wal into the database file

  // calibration
  std::int64_t begin_calibration(const CalibrationStart& c);
  void record_calibration_eval(std::int64_t calibration_id, int iter, const nlohmann::json& params,
                               const nlohmann::json& simulated, double chi2, bool on_surrogate,
                               const std::vector<std::string>& case_ids);
  void finish_calibration(std::int64_t calibration_id, const nlohmann::json& result, std::int64_t campaign_id,
                          int solver_evaluations, std::size_t solver_cases);
  void fail_calibration(std::int64_t calibration_id, const std::string& reason, std::int64_t campaign_id);

  // surrogates
  std::int64_t save_surrogate(const SurrogateRecord& s);  // the model id

 private:
  std::unique_ptr<Db> db_;
  std::string path_;
};

std::string engine_version();  // "lpbf <version> (<git describe>)", as attempts record it

}  // namespace lpbf::campaign
