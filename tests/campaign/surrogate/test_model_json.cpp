#include <gtest/gtest.h>

#include "campaign/surrogate/cross_validation.hpp"
#include "campaign/surrogate/low_discrepancy.hpp"
#include "campaign/surrogate/surrogate.hpp"
#include "solver/base/error.hpp"
#include "tests/campaign/surrogate/test_functions.hpp"

namespace lpbf::surrogate {
namespace {

const UnitBox kBox = UnitBox::from_bounds(Eigen::Vector2d(-5, 0), Eigen::Vector2d(10, 15));

class ModelRoundTrip : public ::testing::TestWithParam<ModelKind> {};

TEST_P(ModelRoundTrip, ReloadedModelPredictsBitIdentically) {
  const Eigen::MatrixXd X = kBox.from_unit(sobol_points(25, 2));
  const Eigen::VectorXd y = testing::branin_rows(X);
  ModelSpec spec;
  spec.kind = GetParam();
  Surrogate s = Surrogate::fit(spec, {"laser.power_W", "laser.speed_m_per_s"}, "melt_pool.depth_m", X, y);
  s.set_cross_validation(cross_validate(spec, X, y, 5).to_json());
  const std::string text = s.to_json().dump();
  const Surrogate r = Surrogate::from_json(nlohmann::json::parse(text));
  EXPECT_EQ(r.kind(), GetParam());
  EXPECT_EQ(r.inputs(), s.inputs());
  EXPECT_EQ(r.response(), s.response());
  EXPECT_EQ(r.training_hash(), s.training_hash());
  EXPECT_EQ(r.cross_validation(), s.cross_validation());
  const Eigen::MatrixXd Q = kBox.from_unit(sobol_points(300, 2, 100));
  const Prediction a = s.predict(Q), b = r.predict(Q);
  for (Eigen::Index i = 0; i < Q.rows(); ++i) {
    EXPECT_EQ(a.mean[i], b.mean[i]) << "point " << i;
    EXPECT_EQ(a.variance[i], b.variance[i]) << "point " << i;
  }
  EXPECT_EQ(r.to_json().dump(), text);
}

INSTANTIATE_TEST_SUITE_P(Kinds, ModelRoundTrip, ::testing::Values(ModelKind::Gp, ModelKind::Quadratic),
                         [](const auto& info) { return model_kind_name(info.param); });

TEST(ModelJson, TrainingHashChangesWithTheDataAndAlteredFilesAreRefused) {
  const Eigen::MatrixXd X = kBox.from_unit(sobol_points(12, 2));
  Eigen::VectorXd y = testing::branin_rows(X);
  ModelSpec spec;
  spec.kind = ModelKind::Quadratic;
  const Surrogate a = Surrogate::fit(spec, {"a", "b"}, "r", X, y);
  y[3] += 1e-9;
  const Surrogate b = Surrogate::fit(spec, {"a", "b"}, "r", X, y);
  EXPECT_NE(a.training_hash(), b.training_hash());
  EXPECT_EQ(a.training_hash().size(), 64u);
  nlohmann::json j = a.to_json();
  j["model"]["y"][0] = 123.0;
  EXPECT_THROW(Surrogate::from_json(j), Error);
  EXPECT_THROW(Surrogate::from_json(nlohmann::json{{"format", "other"}}), Error);
}

}  // namespace
}  // namespace lpbf::surrogate
