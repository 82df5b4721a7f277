#pragma once
// Full second-order response surface y = b0 + sum b_i z_i + sum_{i<=j} b_ij z_i z_j, fitted by
// least squares (column-pivoted QR) on centred inputs z = 2u - 1 (u in the unit box): the
// cheap baseline next to the GP. The prediction variance is that of the fitted mean,
// s^2 f(x)^T (F^T F)^-1 f(x) with s^2 = RSS / (n - p) (Montgomery, Design and Analysis of
// Experiments, sec. 10.6); it needs n > p points, p = (d+1)(d+2)/2.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "campaign/surrogate/prediction.hpp"
#include "campaign/surrogate/unit_box.hpp"

namespace lpbf::surrogate {

class QuadraticSurface {
 public:
  static QuadraticSurface fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                              const std::optional<UnitBox>& box = std::nullopt);
  static std::size_t term_count(Eigen::Index dims) {
    return static_cast<std::size_t>((dims + 1) * (dims + 2) / 2);
  }

  Prediction predict(const Eigen::MatrixXd& X) const;

  const Eigen::VectorXd& coefficients() const { return beta_; }  // in term_names() order
  std::vector<std::string> term_names(const std::vector<std::string>& inputs) const;
  double residual_variance() const { return s2_; }
  const UnitBox& box() const { return box_; }
  const Eigen::MatrixXd& training_x() const { return X_; }
  const Eigen::VectorXd& training_y() const { return y_; }

  nlohmann::json to_json() const;
  static QuadraticSurface from_json(const nlohmann::json& j);

 private:
  Eigen::MatrixXd features(const Eigen::MatrixXd& X) const;  // n x p design matrix
  UnitBox box_;
  Eigen::MatrixXd X_;
  Eigen::VectorXd y_, beta_;
  Eigen::MatrixXd cov_beta_;  // s^2 (F^T F)^-1
  double s2_ = 0;
};

}  // namespace lpbf::surrogate
