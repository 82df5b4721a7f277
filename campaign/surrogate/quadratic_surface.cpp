#include "campaign/surrogate/quadratic_surface.hpp"

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::surrogate {

Eigen::MatrixXd QuadraticSurface::features(const Eigen::MatrixXd& X) const {
  const Eigen::MatrixXd Z = (2.0 * box_.to_unit(X).array() - 1.0).matrix();
  const Eigen::Index d = Z.cols();
  Eigen::MatrixXd F(Z.rows(), static_cast<Eigen::Index>(term_count(d)));
  F.col(0).setOnes();
  F.middleCols(1, d) = Z;
  Eigen::Index c = d + 1;
  for (Eigen::Index i = 0; i < d; ++i)
    for (Eigen::Index j = i; j < d; ++j) F.col(c++) = Z.col(i).cwiseProduct(Z.col(j));
  return F;
}

std::vector<std::string> QuadraticSurface::term_names(const std::vector<std::string>& inputs) const {
  std::vector<std::string> names{"1"};
  for (const auto& n : inputs) names.push_back(fmt::format("z({})", n));
  for (std::size_t i = 0; i < inputs.size(); ++i)
    for (std::size_t j = i; j < inputs.size(); ++j)
      names.push_back(i == j ? fmt::format("z({})^2", inputs[i]) : fmt::format("z({})*z({})", inputs[i], inputs[j]));
  return names;
}

QuadraticSurface QuadraticSurface::fit(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                       const std::optional<UnitBox>& box) {
  if (X.rows() != y.size())
    throw Error(fmt::format("quadratic fit: {} input rows but {} responses", X.rows(), y.size()));
  if (!X.allFinite() || !y.allFinite()) throw Error("quadratic fit: training data contain NaN or infinite values");
  const auto p = static_cast<Eigen::Index>(term_count(X.cols()));
  if (X.rows() <= p)
    throw Error(fmt::format("quadratic fit: {} inputs need more than {} points (one per coefficient plus one for "
                            "the residual variance), got {}",
                            X.cols(), p, X.rows()));
  QuadraticSurface q;
  q.box_ = box ? *box : UnitBox::around(X);
  q.X_ = X;
  q.y_ = y;
  const Eigen::MatrixXd F = q.features(X);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(F);
  if (qr.rank() < p)
    throw Error(fmt::format("quadratic fit: the design points do not determine a quadratic (rank {} < {} "
                            "coefficients); add points off the existing lines/levels",
                            qr.rank(), p));
  q.beta_ = qr.solve(y);
  const double rss = (F * q.beta_ - y).squaredNorm();
  q.s2_ = rss / static_cast<double>(X.rows() - p);
  // (F^T F)^-1 = P R^-1 R^-T P^T from F P = Q R.
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv = R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd P = qr.colsPermutation();
  q.cov_beta_ = q.s2_ * (P * Rinv * Rinv.transpose() * P.transpose());
  return q;
}

Prediction QuadraticSurface::predict(const Eigen::MatrixXd& X) const {
  if (X.cols() != box_.dims())
    throw Error(fmt::format("quadratic predict: {} inputs given, the model has {}", X.cols(), box_.dims()));
  const Eigen::MatrixXd F = features(X);
  return {F * beta_, ((F * cov_beta_).cwiseProduct(F)).rowwise().sum().cwiseMax(0.0)};
}

nlohmann::json QuadraticSurface::to_json() const {
  return {{"scaling", box_.to_json()},
          {"coefficients", vector_to_json(beta_)},
          {"coefficient_covariance", matrix_to_json(cov_beta_)},
          {"residual_variance", s2_},
          {"x", matrix_to_json(X_)},
          {"y", vector_to_json(y_)}};
}

QuadraticSurface QuadraticSurface::from_json(const nlohmann::json& j) {
  for (const char* key : {"scaling", "coefficients", "coefficient_covariance", "residual_variance", "x", "y"})
    if (!j.contains(key)) throw Error(fmt::format("surrogate model JSON: quadratic lacks '{}'", key));
  QuadraticSurface q;
  q.box_ = UnitBox::from_json(j["scaling"]);
  q.beta_ = vector_from_json(j["coefficients"], "coefficients");
  q.cov_beta_ = matrix_from_json(j["coefficient_covariance"], "coefficient_covariance");
  q.s2_ = j["residual_variance"].get<double>();
  q.X_ = matrix_from_json(j["x"], "x");
  q.y_ = vector_from_json(j["y"], "y");
  const auto p = static_cast<Eigen::Index>(term_count(q.box_.dims()));
  if (q.beta_.size() != p || q.cov_beta_.rows() != p || q.cov_beta_.cols() != p)
    throw Error(fmt::format("surrogate model JSON: a quadratic in {} inputs needs {} coefficients", q.box_.dims(), p));
  return q;
}

}  // namespace lpbf::surrogate
