#pragma once
// What `lpbf report` reads from a results database, as plain rows: the campaigns with their
// designs and counts, every case's process-window point, failures, kept fields, fitted
// surrogates and calibrations. Read-only; one scope (one campaign or all of them) per reader.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign {

struct ReportBatch {
  int batch = 0;
  std::string design_path, design_toml, sampler, solver_identity, solver_json, added_utc;
  std::int64_t samples = 0;
};

struct ReportCampaign {
  std::int64_t id = 0;
  std::string name, description, created_utc;
  std::vector<ReportBatch> batches;
  std::int64_t points = 0, dropped = 0;  // design points, and those a constraint dropped
  // Cases by their final state: a result's status (ok, diverged), else the latest attempt's
  // (failed, timeout, crashed, ...), else "not run".
  std::vector<std::pair<std::string, std::int64_t>> status_counts;
  double attempts_wall_s = 0.0;           // summed over every attempt (solver time, all slots)
  std::optional<double> manager_wall_s;   // summed over manager runs (elapsed)
  std::int64_t attempts = 0;
  std::vector<std::string> factor_keys;   // of the first batch, in order
};

struct ReportCase {
  std::string case_id, status, regime;   // regime "" unless a result has one
  std::optional<double> power_W, speed_m_per_s, depth_m, width_m, max_T_K, layer_thickness_m;
};

struct ReportFailure {
  std::string campaign, case_id, status, reason, stderr_tail;
  std::optional<double> power_W, speed_m_per_s, wall_s;
  std::optional<std::int64_t> exit_code, term_signal;
  std::int64_t attempts = 0;
};

struct ReportFields {
  std::string campaign, case_id, kind, path;
  std::optional<double> power_W, speed_m_per_s;
  std::int64_t bytes = 0;
};

struct ReportSurrogate {
  std::int64_t model_id = 0;
  std::string campaign, kind, response, inputs_json, model_json, created_utc;
  std::int64_t training_points = 0;
  std::optional<double> cv_rmse, cv_relative_rmse;
};

struct ReportCalibration {
  std::int64_t id = 0;
  std::string name, campaign, status, reason, mode, algorithm, calibration_path, calibration_toml, data_path, result_json,
      started_utc, finished_utc;
  std::optional<double> chi2;
  std::optional<std::int64_t> solver_evaluations;
};

class ReportReader {
 public:
  // `campaign` "" reads every campaign; otherwise only that one (lpbf::Error, with the names
  // the database holds, when it is not there).
  ReportReader(Db& db, const std::string& campaign);

  const std::vector<ReportCampaign>& campaigns() const { return campaigns_; }
  // The design points of one campaign that have a case, in point order.
  std::vector<ReportCase> cases(const ReportCampaign& c) const;
  // Cases of the scope whose final state is not ok, with their latest attempt.
  std::vector<ReportFailure> failures() const;
  // Field files (HDF5, XDMF) recorded for cases of the scope.
  std::vector<ReportFields> fields() const;
  std::vector<ReportSurrogate> surrogates() const;
  std::vector<ReportCalibration> calibrations() const;
  // Names of the campaigns of the scope that `lpbf study accuracy` made.
  std::vector<std::string> accuracy_studies() const;

 private:
  // " AND <column> IN (ids of the scope)", or "" for the whole database.
  std::string scope(const std::string& column) const;

  Db& db_;
  std::vector<ReportCampaign> campaigns_;
  bool all_ = true;
};

}  // namespace lpbf::campaign
