#pragma once
// Affine map between physical inputs (power_W, speed_m_per_s, ...) and the unit box [0,1]^d.
// Surrogates and optimisers work in the unit box so that length-scales, DIRECT's hypercube
// and initial steps mean the same thing for every input whatever its unit.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace lpbf::surrogate {

struct UnitBox {
  Eigen::VectorXd lower;  // physical value mapped to 0
  Eigen::VectorXd upper;  // physical value mapped to 1

  // The smallest box holding every row of X (rows = points). A column with no spread gets a
  // width of 1 physical unit around its value, so the map stays invertible.
  static UnitBox around(const Eigen::MatrixXd& X);
  // Throws lpbf::Error unless lower < upper in every dimension and the sizes agree.
  static UnitBox from_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

  Eigen::Index dims() const { return lower.size(); }
  Eigen::MatrixXd to_unit(const Eigen::MatrixXd& X) const;     // rows are points
  Eigen::MatrixXd from_unit(const Eigen::MatrixXd& U) const;
  Eigen::VectorXd point_to_unit(const Eigen::VectorXd& x) const;
  Eigen::VectorXd point_from_unit(const Eigen::VectorXd& u) const;

  nlohmann::json to_json() const;
  static UnitBox from_json(const nlohmann::json& j);
};

// Eigen <-> JSON (exact doubles: nlohmann writes shortest round-trip text).
nlohmann::json vector_to_json(const Eigen::VectorXd& v);
nlohmann::json matrix_to_json(const Eigen::MatrixXd& m);  // array of rows
Eigen::VectorXd vector_from_json(const nlohmann::json& j, const char* what);
Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const char* what);

}  // namespace lpbf::surrogate
