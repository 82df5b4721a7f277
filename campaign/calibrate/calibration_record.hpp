#pragma once
// A calibration run in the results database (results_schema/002): the `calibration` row
// (running -> done | failed, with the result document) and one `calib_eval` row per objective
// evaluation, on the solver or on its surrogate, with the solver cases behind it.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/store/campaign_store.hpp"

namespace lpbf::calibrate {

class CalibrationRecord {
 public:
  CalibrationRecord(const std::string& db_path, const CalibrationSpec& spec);  // inserts a 'running' row
  std::int64_t id() const { return id_; }
  void evaluation(const CalibrationSpec& spec, const Eigen::VectorXd& params, const Eigen::VectorXd& simulated, double chi2,
                  bool on_surrogate, const std::vector<std::string>& case_ids);
  void finish(const nlohmann::json& result, std::int64_t campaign_id, int solver_evaluations, std::size_t solver_cases);
  void fail(const std::string& reason, std::int64_t campaign_id);

 private:
  std::unique_ptr<campaign::CampaignStore> store_;
  std::int64_t id_ = 0;
  int iter_ = 0;
};

}  // namespace lpbf::calibrate
