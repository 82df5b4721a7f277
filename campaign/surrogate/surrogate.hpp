#pragma once
// A fitted surrogate of one response over named inputs: the GP or the quadratic baseline
// behind one interface, with the JSON form stored in the database. A model reloaded from
// its JSON predicts bit-identically (the JSON keeps exact doubles and the factorisation's
// jitter; the factorisation is recomputed by the same code path).
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "campaign/surrogate/gaussian_process.hpp"
#include "campaign/surrogate/quadratic_surface.hpp"

namespace lpbf::surrogate {

enum class ModelKind { Gp, Quadratic };
std::string model_kind_name(ModelKind k);              // "gp" | "quadratic"
ModelKind model_kind_from_name(const std::string& s);  // throws lpbf::Error listing the choices

struct ModelSpec {
  ModelKind kind = ModelKind::Gp;
  GpOptions gp{};
};

class Surrogate {
 public:
  // X: n x inputs.size() in physical units; y: the response.
  static Surrogate fit(const ModelSpec& spec, std::vector<std::string> inputs, std::string response,
                       const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                       const std::optional<UnitBox>& box = std::nullopt);

  Prediction predict(const Eigen::MatrixXd& X) const;

  ModelKind kind() const { return model_.index() == 0 ? ModelKind::Gp : ModelKind::Quadratic; }
  const std::vector<std::string>& inputs() const { return inputs_; }
  const std::string& response() const { return response_; }
  const UnitBox& box() const;
  const Eigen::MatrixXd& training_x() const;
  const Eigen::VectorXd& training_y() const;
  const GaussianProcess* gp() const { return std::get_if<GaussianProcess>(&model_); }
  // SHA-256 (hex) of the canonical JSON of {inputs, response, x, y}: the training-set identity.
  std::string training_hash() const;
  // The fitted hyper-parameters (GP) or coefficients (quadratic), for the database and reports.
  nlohmann::json hyper_json() const;

  // Cross-validation summary (cross_validation.hpp) carried with the model; null until set.
  const nlohmann::json& cross_validation() const { return cv_; }
  void set_cross_validation(nlohmann::json cv) { cv_ = std::move(cv); }

  nlohmann::json to_json() const;
  static Surrogate from_json(const nlohmann::json& j);

 private:
  std::vector<std::string> inputs_;
  std::string response_;
  std::variant<GaussianProcess, QuadraticSurface> model_;
  nlohmann::json cv_;
};

}  // namespace lpbf::surrogate
