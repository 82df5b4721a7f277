#include "campaign/surrogate/surrogate.hpp"

#include <cmath>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/base/sha256.hpp"

namespace lpbf::surrogate {

namespace {
constexpr const char* kFormat = "lpbf-surrogate-1";
}

std::string model_kind_name(ModelKind k) { return k == ModelKind::Gp ? "gp" : "quadratic"; }

ModelKind model_kind_from_name(const std::string& s) {
  if (s == "gp") return ModelKind::Gp;
  if (s == "quadratic") return ModelKind::Quadratic;
  throw Error("unknown surrogate kind '" + s + "': expected \"gp\" or \"quadratic\"");
}

Surrogate Surrogate::fit(const ModelSpec& spec, std::vector<std::string> inputs, std::string response,
                         const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const std::optional<UnitBox>& box) {
  if (static_cast<Eigen::Index>(inputs.size()) != X.cols())
    throw Error(fmt::format("surrogate fit: {} input names for {} input columns", inputs.size(), X.cols()));
  Surrogate s;
  s.inputs_ = std::move(inputs);
  s.response_ = std::move(response);
  if (spec.kind == ModelKind::Gp)
    s.model_ = GaussianProcess::fit(X, y, spec.gp, box);
  else
    s.model_ = QuadraticSurface::fit(X, y, box);
  return s;
}

Prediction Surrogate::predict(const Eigen::MatrixXd& X) const {
  return std::visit([&](const auto& m) { return m.predict(X); }, model_);
}

const UnitBox& Surrogate::box() const {
  return std::visit([](const auto& m) -> const UnitBox& { return m.box(); }, model_);
}
const Eigen::MatrixXd& Surrogate::training_x() const {
  return std::visit([](const auto& m) -> const Eigen::MatrixXd& { return m.training_x(); }, model_);
}
const Eigen::VectorXd& Surrogate::training_y() const {
  return std::visit([](const auto& m) -> const Eigen::VectorXd& { return m.training_y(); }, model_);
}

std::string Surrogate::training_hash() const {
  const nlohmann::json t = {{"inputs", inputs_},
                            {"response", response_},
                            {"x", matrix_to_json(training_x())},
                            {"y", vector_to_json(training_y())}};
  return sha256_hex(t.dump());
}

nlohmann::json Surrogate::hyper_json() const {
  nlohmann::json h;
  if (const auto* g = gp()) {
    h["kernel"] = kernel_name(g->kernel());
    nlohmann::json ls = nlohmann::json::object();
    const UnitBox& b = g->box();
    for (std::size_t i = 0; i < inputs_.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      const double lu = std::exp(g->hyper().log_lengthscale[k]);
      ls[inputs_[i]] = {{"unit_box", lu}, {"physical", lu * (b.upper[k] - b.lower[k])}};
    }
    h["lengthscale"] = ls;
    h["signal_sd"] = std::sqrt(std::exp(g->hyper().log_signal_variance)) * g->y_sd();
    h["noise_sd"] = std::sqrt(std::exp(g->hyper().log_noise_variance)) * g->y_sd();
    h["jitter"] = g->jitter();
    h["log_marginal_likelihood"] = g->log_marginal_likelihood();
  } else {
    const auto& q = std::get<QuadraticSurface>(model_);
    const auto names = q.term_names(inputs_);
    nlohmann::json c = nlohmann::json::object();
    for (std::size_t i = 0; i < names.size(); ++i) c[names[i]] = q.coefficients()[static_cast<Eigen::Index>(i)];
    h["coefficients_centred_inputs"] = c;
    h["residual_sd"] = std::sqrt(q.residual_variance());
  }
  return h;
}

nlohmann::json Surrogate::to_json() const {
  nlohmann::json j = {{"format", kFormat},
                      {"kind", model_kind_name(kind())},
                      {"inputs", inputs_},
                      {"response", response_},
                      {"training_sha256", training_hash()},
                      {"hyper", hyper_json()},
                      {"cross_validation", cv_}};
  j["model"] = std::visit([](const auto& m) { return m.to_json(); }, model_);
  return j;
}

Surrogate Surrogate::from_json(const nlohmann::json& j) {
  if (!j.is_object() || j.value("format", "") != kFormat)
    throw Error(fmt::format("surrogate model JSON: expected \"format\": \"{}\"", kFormat));
  for (const char* key : {"kind", "inputs", "response", "model"})
    if (!j.contains(key)) throw Error(fmt::format("surrogate model JSON: missing '{}'", key));
  Surrogate s;
  s.inputs_ = j["inputs"].get<std::vector<std::string>>();
  s.response_ = j["response"].get<std::string>();
  if (model_kind_from_name(j["kind"].get<std::string>()) == ModelKind::Gp)
    s.model_ = GaussianProcess::from_json(j["model"]);
  else
    s.model_ = QuadraticSurface::from_json(j["model"]);
  if (s.box().dims() != static_cast<Eigen::Index>(s.inputs_.size()))
    throw Error("surrogate model JSON: the number of inputs does not match the model");
  if (j.contains("cross_validation")) s.cv_ = j["cross_validation"];
  if (j.contains("training_sha256") && j["training_sha256"] != s.training_hash())
    throw Error("surrogate model JSON: the training data do not match 'training_sha256' (file altered?)");
  return s;
}

}  // namespace lpbf::surrogate
