#pragma once
// Surrogates and the results database: the training set of a campaign (inputs read from each
// finished case's resolved scene, the response from its summary.json), and fitted models kept
// in the `surrogate` table (results_schema/002) or in a JSON file.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "campaign/store/campaign_store.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/surrogate/surrogate.hpp"

namespace lpbf::surrogate {

struct TrainingSet {
  std::vector<std::string> inputs;  // dotted scene keys, e.g. laser.power_W
  std::string response;             // dotted summary.json path, e.g. melt_pool.depth_m
  Eigen::MatrixXd X;                // one row per case, physical units
  Eigen::VectorXd y;
  std::vector<std::string> case_ids, regimes;
  int skipped = 0;                  // finished cases whose response is missing or not finite
  std::int64_t campaign_id = 0;
};

// Inputs may be dotted scene keys or their `results`-view column names (power_W); the response
// a dotted summary path or a `result` column name (melt_depth_m -> melt_pool.depth_m).
// Throws lpbf::Error naming the database, campaign, key or column when something is missing.
TrainingSet load_training_set(campaign::ResultsReader& rd, const std::string& campaign, const std::vector<std::string>& inputs,
                              const std::string& response);

// "melt_depth_m" -> "melt_pool.depth_m"; a dotted path is returned unchanged.
std::string canonical_response(const std::string& name);

// Insert into `surrogate`; returns the model id.
std::int64_t save_model(campaign::CampaignStore& store, const Surrogate& model, std::int64_t campaign_id, const std::string& created_utc);

// `ref` is a model id in the database ("3") or a JSON file written by `surrogate fit --out`.
Surrogate load_model(const std::string& db_path, const std::string& ref);

}  // namespace lpbf::surrogate
