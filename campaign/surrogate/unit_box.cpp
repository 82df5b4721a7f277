#include "campaign/surrogate/unit_box.hpp"

#include <cmath>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::surrogate {

UnitBox UnitBox::around(const Eigen::MatrixXd& X) {
  if (X.rows() == 0) throw Error("surrogate: no training points");
  UnitBox b{X.colwise().minCoeff().transpose(), X.colwise().maxCoeff().transpose()};
  for (Eigen::Index d = 0; d < b.dims(); ++d)
    if (!(b.upper[d] > b.lower[d])) {
      b.lower[d] -= 0.5;
      b.upper[d] += 0.5;
    }
  return b;
}

UnitBox UnitBox::from_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  if (lower.size() != upper.size())
    throw Error(fmt::format("bounds: {} lower values but {} upper values", lower.size(), upper.size()));
  for (Eigen::Index d = 0; d < lower.size(); ++d)
    if (!(upper[d] > lower[d]) || !std::isfinite(lower[d]) || !std::isfinite(upper[d]))
      throw Error(fmt::format("bounds of input {}: expected finite lower < upper, got [{}, {}]", d, lower[d], upper[d]));
  return UnitBox{lower, upper};
}

Eigen::MatrixXd UnitBox::to_unit(const Eigen::MatrixXd& X) const {
  const Eigen::RowVectorXd width = (upper - lower).transpose();
  return (X.rowwise() - lower.transpose()).array().rowwise() / width.array();
}

Eigen::MatrixXd UnitBox::from_unit(const Eigen::MatrixXd& U) const {
  const Eigen::RowVectorXd width = (upper - lower).transpose();
  return (U.array().rowwise() * width.array()).matrix().rowwise() + lower.transpose();
}

Eigen::VectorXd UnitBox::point_to_unit(const Eigen::VectorXd& x) const {
  return to_unit(x.transpose()).row(0).transpose();
}

Eigen::VectorXd UnitBox::point_from_unit(const Eigen::VectorXd& u) const {
  return from_unit(u.transpose()).row(0).transpose();
}

nlohmann::json UnitBox::to_json() const { return {{"lower", vector_to_json(lower)}, {"upper", vector_to_json(upper)}}; }

UnitBox UnitBox::from_json(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("lower") || !j.contains("upper"))
    throw Error("surrogate model JSON: 'scaling' needs 'lower' and 'upper'");
  return from_bounds(vector_from_json(j["lower"], "scaling.lower"), vector_from_json(j["upper"], "scaling.upper"));
}

nlohmann::json vector_to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) a.push_back(vector_to_json(m.row(i).transpose()));
  return a;
}

Eigen::VectorXd vector_from_json(const nlohmann::json& j, const char* what) {
  if (!j.is_array()) throw Error(fmt::format("surrogate model JSON: '{}' must be an array of numbers", what));
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) throw Error(fmt::format("surrogate model JSON: '{}'[{}] is not a number", what, i));
    v[static_cast<Eigen::Index>(i)] = j[i].get<double>();
  }
  return v;
}

Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const char* what) {
  if (!j.is_array()) throw Error(fmt::format("surrogate model JSON: '{}' must be an array of rows", what));
  if (j.empty()) return Eigen::MatrixXd(0, 0);
  const auto cols = static_cast<Eigen::Index>(j[0].size());
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), cols);
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Eigen::VectorXd row = vector_from_json(j[i], what);
    if (row.size() != cols) throw Error(fmt::format("surrogate model JSON: '{}' row {} has {} values, expected {}", what, i, row.size(), cols));
    m.row(static_cast<Eigen::Index>(i)) = row.transpose();
  }
  return m;
}

}  // namespace lpbf::surrogate
