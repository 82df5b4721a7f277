#pragma once
// The calibration's solver, run through the campaign engine: a batch of parameter vectors
// becomes one case per (vector, data row), registered as design points of a campaign
// "calibration:<name>:<hash>" in the results database and run by `campaign run/extend`
// (local pool, retries, time limit, provenance). Cases are content-addressed, so a vector
// evaluated before - in this run, an interrupted one, or another campaign - is read back from
// the database instead of being solved again: a rerun of a deterministic optimiser replays.
// The campaign name carries a hash of the base scene, its overrides and the solver identity,
// so a changed scene or a rebuilt solver starts a new campaign instead of mixing results.
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/calibrate/observations.hpp"
#include "campaign/design.hpp"
#include "campaign/manager.hpp"

namespace lpbf::calibrate {

struct EngineOptions {
  std::string db;
  int jobs = 0;              // 0: 1
  double timeout_s = 900.0;  // per case
  int retries = 1;
  bool quiet = false;        // no engine progress lines
};

class CampaignSimulator {
 public:
  CampaignSimulator(const CalibrationSpec& spec, const CalibrationProblem& problem, EngineOptions options);

  // Simulated value of every observation (columns) for each parameter vector (rows); NaN where
  // the case failed or its summary lacks the quantity.
  Eigen::MatrixXd operator()(const Eigen::MatrixXd& params);

  const std::string& campaign_name() const { return name_; }
  std::int64_t campaign_id() const { return campaign_id_; }
  // Case ids (one per data row) of a parameter vector evaluated before; empty if unknown.
  std::vector<std::string> case_ids(const Eigen::VectorXd& params) const;
  int cases_solved() const { return solved_; }            // cases the engine was asked to run
  std::size_t cases_used() const { return used_.size(); }  // distinct cases behind all evaluations

 private:
  std::vector<campaign::Point> points_for(const Eigen::MatrixXd& params) const;
  campaign::Design design_for(const std::vector<campaign::Point>& points) const;

  const CalibrationSpec& spec_;
  const CalibrationProblem& problem_;
  EngineOptions opt_;
  std::string name_;
  std::filesystem::path design_file_;  // names the design in records; nothing is written there
  campaign::SolverInfo solver_;
  std::int64_t campaign_id_ = 0;
  int batches_ = 0, solved_ = 0;
  std::map<std::vector<double>, std::vector<std::string>> ids_;  // parameter vector -> case per row
  std::set<std::string> used_;
};

}  // namespace lpbf::calibrate
