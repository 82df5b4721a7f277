#include "campaign/calibrate/calibration_record.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/core.h>

#include "solver/base/sha256.hpp"
#include "solver/base/error.hpp"

namespace lpbf::calibrate {

using nlohmann::json;

CalibrationRecord::CalibrationRecord(const std::string& db_path, const CalibrationSpec& spec)
    : store_(std::make_unique<campaign::CampaignStore>(db_path)) {
  std::ifstream in(spec.file);
  std::stringstream text;
  text << in.rdbuf();
  campaign::CalibrationStart c;
  c.name = spec.name;
  c.calibration_path = spec.file.string();
  c.calibration_toml = text.str();
  c.data_path = spec.data.string();
  c.data_sha256 = sha256_file(spec.data);
  c.mode = mode_name(spec.mode);
  c.algorithm = algorithm_name(spec.algorithm);
  auto tx = store_->transaction();
  id_ = store_->begin_calibration(c);
  tx.commit();
}

void CalibrationRecord::evaluation(const CalibrationSpec& spec, const Eigen::VectorXd& params, const Eigen::VectorXd& simulated,
                                   double chi2, bool on_surrogate, const std::vector<std::string>& case_ids) {
  json p = json::object(), s = json::array();
  for (std::size_t k = 0; k < spec.parameters.size(); ++k) p[spec.parameters[k].key] = params[static_cast<Eigen::Index>(k)];
  for (Eigen::Index i = 0; i < simulated.size(); ++i)
    s.push_back(std::isfinite(simulated[i]) ? json(simulated[i]) : json(nullptr));
  auto tx = store_->transaction();
  store_->record_calibration_eval(id_, ++iter_, p, s, chi2, on_surrogate, case_ids);
  tx.commit();
}

void CalibrationRecord::finish(const json& result, std::int64_t campaign_id, int solver_evaluations, std::size_t solver_cases) {
  auto tx = store_->transaction();
  store_->finish_calibration(id_, result, campaign_id, solver_evaluations, solver_cases);
  tx.commit();
}

void CalibrationRecord::fail(const std::string& reason, std::int64_t campaign_id) {
  auto tx = store_->transaction();
  store_->fail_calibration(id_, reason, campaign_id);
  tx.commit();
}

}  // namespace lpbf::calibrate
