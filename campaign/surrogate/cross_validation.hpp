#pragma once
// k-fold cross-validation of a surrogate specification: each fold is predicted by a model
// refitted (hyper-parameters included) on the other folds, so the error is an honest
// out-of-sample estimate, not the training residual.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "campaign/surrogate/surrogate.hpp"

namespace lpbf::surrogate {

struct CrossValidation {
  int folds = 0;
  double rmse = 0;           // response units
  double relative_rmse = 0;  // rmse / sample sd of the responses: 1 = no better than the mean
  double max_abs_error = 0;
  // Mean of ((y - mean)/sd)^2 over held-out points: ~1 when the predicted variance is honest,
  // >> 1 when the model is over-confident.
  double mean_squared_z = 0;
  Eigen::VectorXd predicted, predicted_sd;  // held-out prediction per training point

  // What the database stores: the scalars and the held-out predictions (null where not finite),
  // in training-point order, for parity plots.
  nlohmann::json to_json() const;
};

// Folds are a seeded shuffle of the points dealt round-robin; folds > n is clamped to n
// (leave-one-out). Throws lpbf::Error when a fold's training part cannot be fitted.
CrossValidation cross_validate(const ModelSpec& spec, const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                               int folds = 5, unsigned seed = 1);

}  // namespace lpbf::surrogate
