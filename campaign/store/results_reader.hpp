#pragma once
// The one reader of a results database: what status, export, query, surrogate training,
// calibration and the accuracy study read. Opened read-only (query_only, never blocking the
// writer), or over a CampaignStore's own connection (CampaignStore::reader()).
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign {

struct CampaignRef {
  std::int64_t id = 0;
  std::string name;
};

struct PointCounts {
  std::int64_t points = 0, with_case = 0, cases = 0;  // with_case: not dropped by a constraint
};

struct RunRecord {                   // a manager run
  std::string host;
  std::int64_t pid = 0, jobs = 0, mpi_ranks = 0;
  std::string started_utc, heartbeat_utc;
  std::optional<std::string> finished_utc;
  std::string outcome;               // "" while unfinished
};

struct FailureRecord {               // the latest attempt of a case without an ok result
  std::string case_id, status, reason;
  std::optional<std::int64_t> exit_code, signal;
  std::int64_t attempt_no = 0;
  std::string workdir, stderr_tail;
  nlohmann::json values;             // of the case's first point in the campaign
};

struct BatchSummary {                // the batches of a campaign
  std::int64_t batches = 0;
  int last_batch = -1;
  std::uint64_t sobol_samples = 0;   // points sobol batches drew (the next batch's offset)
};

struct AttemptRecord {
  int attempt_no = 0;
  std::string status, reason;        // reason "" when none
};

struct CaseResult {
  std::string status;                // ok | diverged
  nlohmann::json summary;            // summary.json
};

struct FinishedCase {                // a case with an ok result, for training sets
  std::string case_id;
  nlohmann::json key;                // key_json: {"scene": ..., ...}
  nlohmann::json summary;
};

struct StudyCaseRecord {             // one point of a study campaign, in point order
  nlohmann::json point;              // values_json
  std::string case_id;
  std::optional<std::string> result_status;  // null without a result
  nlohmann::json summary;            // null without a result
  std::optional<double> wall_s, cpu_s;
  std::optional<std::int64_t> max_rss_kB;
  std::optional<std::string> latest_attempt_status, reason;
};

class ResultsReader {
 public:
  explicit ResultsReader(const std::string& path);  // open_reader: refuses a missing or foreign file
  explicit ResultsReader(Db& db);                   // a connection owned elsewhere
  ~ResultsReader();
  ResultsReader(ResultsReader&&) noexcept;

  const std::string& path() const { return db_->path(); }

  // campaigns
  std::vector<CampaignRef> campaigns(const std::string& only = "");  // in creation order
  std::optional<std::int64_t> campaign_id(const std::string& name);
  // Throws lpbf::Error naming the database, `name` and the campaigns it holds when none is called `name`.
  void require_campaign(const std::string& name);
  BatchSummary batches(const std::string& campaign);
  std::vector<std::string> fingerprints(const std::string& campaign);
  std::set<std::string> case_ids(const std::string& campaign);  // of its points (dropped ones have none)
  std::optional<std::string> design_toml(const std::string& campaign, int batch);  // as registered

  // status
  PointCounts point_counts(std::int64_t campaign_id);
  // State of each case: its result if any, else its latest attempt (lost/cancelled/none = queued).
  std::vector<std::pair<std::string, std::int64_t>> case_states(std::int64_t campaign_id);
  std::vector<double> result_walls_s(std::int64_t campaign_id);  // ascending
  std::optional<RunRecord> latest_run(std::int64_t campaign_id);
  std::vector<FailureRecord> failures(std::int64_t campaign_id);

  // results
  std::set<std::string> finished_case_ids();  // every case with a result
  std::optional<CaseResult> result(const std::string& case_id);
  std::vector<AttemptRecord> attempts(const std::string& case_id);  // in attempt order
  std::vector<FinishedCase> ok_cases(std::int64_t campaign_id);  // in first-point order
  std::vector<StudyCaseRecord> study_cases(const std::string& campaign);

  // export and query
  Stmt export_rows(const std::string& campaign);      // "": every case (results view)
  std::vector<std::string> results_columns();         // of the results view
  Stmt user_query(const std::string& sql);            // prepare_user_query's checks

  // surrogates
  bool has_surrogates_table();
  std::int64_t surrogate_count();
  std::optional<std::string> surrogate_model_json(std::int64_t model_id);
  std::optional<std::string> surrogate_campaign(std::int64_t model_id);


 private:
  std::unique_ptr<Db> owned_;
  Db* db_;
};

}  // namespace lpbf::campaign
