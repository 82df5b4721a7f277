#include "campaign/calibrate/calibration_record.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/core.h>

#include "solver/base/sha256.hpp"
#include "campaign/store.hpp"
#include "solver/base/error.hpp"

namespace lpbf::calibrate {

using nlohmann::json;

CalibrationRecord::CalibrationRecord(const std::string& db_path, const CalibrationSpec& spec)
    : db_(campaign::open_writer(db_path)) {
  std::ifstream in(spec.file);
  std::stringstream text;
  text << in.rdbuf();
  campaign::Transaction tx(*db_);
  campaign::Stmt(*db_,
                 "INSERT INTO calibration(name, calibration_path, calibration_toml, data_path, data_sha256, mode, algorithm, status, "
                 "started_utc) VALUES (?,?,?,?,?,?,?,'running',?)")
      .bind(1, spec.name).bind(2, spec.file.string()).bind(3, text.str()).bind(4, spec.data.string())
      .bind(5, sha256_file(spec.data)).bind(6, mode_name(spec.mode)).bind(7, algorithm_name(spec.algorithm))
      .bind(8, campaign::utc_now()).run();
  id_ = db_->last_insert_id();
  tx.commit();
}

void CalibrationRecord::evaluation(const CalibrationSpec& spec, const Eigen::VectorXd& params, const Eigen::VectorXd& simulated,
                                   double chi2, bool on_surrogate, const std::vector<std::string>& case_ids) {
  json p = json::object(), s = json::array();
  for (std::size_t k = 0; k < spec.parameters.size(); ++k) p[spec.parameters[k].key] = params[static_cast<Eigen::Index>(k)];
  for (Eigen::Index i = 0; i < simulated.size(); ++i)
    s.push_back(std::isfinite(simulated[i]) ? json(simulated[i]) : json(nullptr));
  campaign::Transaction tx(*db_);
  campaign::Stmt st(*db_,
                    "INSERT INTO calib_eval(calibration_id, iter, params_json, simulated_json, chi2, on_surrogate, case_ids_json) "
                    "VALUES (?,?,?,?,?,?,?)");
  st.bind(1, id_).bind(2, ++iter_).bind(3, p.dump()).bind(4, s.dump()).bind(5, chi2).bind(6, on_surrogate ? 1 : 0);
  if (case_ids.empty()) st.bind_null(7);
  else st.bind(7, json(case_ids).dump());
  st.run();
  tx.commit();
}

void CalibrationRecord::finish(const json& result, std::int64_t campaign_id, int solver_evaluations, std::size_t solver_cases) {
  campaign::Transaction tx(*db_);
  campaign::Stmt st(*db_,
                    "UPDATE calibration SET status = 'done', chi2 = ?, solver_evaluations = ?, solver_cases = ?, result_json = ?, "
                    "campaign_id = ?, finished_utc = ? WHERE calibration_id = ?");
  st.bind(1, result.at("chi2").get<double>()).bind(2, solver_evaluations).bind(3, static_cast<std::int64_t>(solver_cases))
      .bind(4, result.dump());
  if (campaign_id > 0) st.bind(5, campaign_id);
  else st.bind_null(5);
  st.bind(6, campaign::utc_now()).bind(7, id_).run();
  tx.commit();
}

void CalibrationRecord::fail(const std::string& reason, std::int64_t campaign_id) {
  campaign::Transaction tx(*db_);
  campaign::Stmt st(*db_, "UPDATE calibration SET status = 'failed', reason = ?, campaign_id = ?, finished_utc = ? WHERE calibration_id = ?");
  st.bind(1, reason);
  if (campaign_id > 0) st.bind(2, campaign_id);
  else st.bind_null(2);
  st.bind(3, campaign::utc_now()).bind(4, id_).run();
  tx.commit();
}

}  // namespace lpbf::calibrate
