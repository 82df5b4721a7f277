#include "campaign/surrogate/cross_validation.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::surrogate {

nlohmann::json CrossValidation::to_json() const {
  return {{"folds", folds},
          {"rmse", rmse},
          {"relative_rmse", relative_rmse},
          {"max_abs_error", max_abs_error},
          {"mean_squared_z", mean_squared_z}};
}

CrossValidation cross_validate(const ModelSpec& spec, const Eigen::MatrixXd& X, const Eigen::VectorXd& y, int folds,
                               unsigned seed) {
  const auto n = static_cast<int>(y.size());
  if (folds < 2) throw Error(fmt::format("cross-validation: needs at least 2 folds, got {}", folds));
  if (n < 3) throw Error(fmt::format("cross-validation: needs at least 3 points, got {}", n));
  folds = std::min(folds, n);
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);

  CrossValidation cv;
  cv.folds = folds;
  cv.predicted.resize(n);
  cv.predicted_sd.resize(n);
  const std::vector<std::string> names(static_cast<std::size_t>(X.cols()), "x");
  for (int f = 0; f < folds; ++f) {
    std::vector<int> train, test;
    for (int p = 0; p < n; ++p) (p % folds == f ? test : train).push_back(order[static_cast<std::size_t>(p)]);
    const Eigen::MatrixXd Xt = X(train, Eigen::all);
    const Eigen::VectorXd yt = y(train);
    Surrogate s;
    try {
      s = Surrogate::fit(spec, names, "y", Xt, yt);
    } catch (const Error& e) {
      throw Error(fmt::format("cross-validation fold {} of {} ({} training points): {}", f + 1, folds, train.size(),
                              e.what()));
    }
    const Prediction p = s.predict(X(test, Eigen::all));
    for (std::size_t i = 0; i < test.size(); ++i) {
      cv.predicted[test[i]] = p.mean[static_cast<Eigen::Index>(i)];
      cv.predicted_sd[test[i]] = std::sqrt(p.variance[static_cast<Eigen::Index>(i)]);
    }
  }
  const Eigen::ArrayXd err = cv.predicted - y;
  cv.rmse = std::sqrt(err.square().mean());
  cv.max_abs_error = err.abs().maxCoeff();
  const double mean = y.mean();
  const double sd = std::sqrt((y.array() - mean).square().sum() / static_cast<double>(n - 1));
  cv.relative_rmse = sd > 0 ? cv.rmse / sd : 0.0;
  cv.mean_squared_z = (err.square() / cv.predicted_sd.array().square().max(1e-300)).mean();
  return cv;
}

}  // namespace lpbf::surrogate
