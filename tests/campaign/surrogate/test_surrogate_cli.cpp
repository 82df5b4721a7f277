// End to end: a tiny campaign run with the fake solver (melt depth 2e-7 P / sqrt(v) m, width
// 3e-7 P / sqrt(v) m), then `lpbf surrogate fit / predict / map` on its database.
#include <cmath>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/campaign/helpers.hpp"

namespace {

using namespace lpbf::campaign::test;

// The fake solver's closed forms (tests/campaign/fake_solver.sh).
double fake_depth_m(double P, double v) { return 2e-7 * P / std::sqrt(v); }

struct Campaign {
  fs::path dir;
};

// 4 powers x 4 speeds over [100, 250] W x [0.4, 1.3] m/s.
fs::path tiny_campaign(const std::string& name) {
  return finished_campaign(name, "tiny", "t.db", "[100.0, 150.0, 200.0, 250.0]", "[0.4, 0.7, 1.0, 1.3]");
}

std::string model_id(const std::string& out) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(out, m, std::regex("model_id = ([0-9]+)"))) << out;
  return m.size() > 1 ? m[1].str() : "0";
}

TEST(SurrogateCli, FitStoresACrossValidatedModelThatPredictsTheSolversFunction) {
  const auto dir = tiny_campaign("surrogate-fit");
  const auto fit = run_lpbf({"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "laser.power_W,laser.speed_m_per_s",
                             "--response", "melt_depth_m", "--out", "depth.json"},
                            dir);
  ASSERT_EQ(fit.code, 0) << fit.err;
  const auto id = model_id(fit.out);
  EXPECT_NE(fit.out.find("melt_pool.depth_m"), std::string::npos) << fit.out;
  EXPECT_NE(fit.out.find("Sobol"), std::string::npos) << fit.out;
  const auto db = dir / "t.db";
  EXPECT_EQ(count(db, "SELECT count(*) FROM surrogate WHERE model_id = " + id +
                          " AND kind = 'gp' AND training_points = 16 AND cv_folds = 5 AND cv_rmse > 0 AND response = 'melt_pool.depth_m' "
                          "AND campaign_id = (SELECT campaign_id FROM campaign WHERE name = 'tiny')"),
            1);
  // Out-of-sample error of a GP on 16 points of this smooth function: well under 5 % of the
  // response's spread (relative RMSE = CV RMSE / sd of the depths).
  EXPECT_EQ(count(db, "SELECT count(*) FROM surrogate WHERE model_id = " + id + " AND cv_relative_rmse < 0.05"), 1)
      << rows(db, "SELECT cv_json FROM surrogate").front();

  // Inside the training box the GP reproduces the solver's closed form to 1 %.
  for (const auto& [P, v] : {std::pair{125.0, 0.55}, std::pair{220.0, 1.15}, std::pair{175.0, 0.85}}) {
    const std::string at = "laser.power_W=" + std::to_string(P) + ",laser.speed_m_per_s=" + std::to_string(v);
    const auto pr = run_lpbf({"surrogate", "predict", "--db", "t.db", "--model", id, "--at", at, "--json"}, dir);
    ASSERT_EQ(pr.code, 0) << pr.err;
    const auto j = nlohmann::json::parse(pr.out).at(0);
    EXPECT_NEAR(j.at("mean").get<double>(), fake_depth_m(P, v), 0.01 * fake_depth_m(P, v)) << at;
    EXPECT_GT(j.at("sd").get<double>(), 0.0);
    EXPECT_TRUE(j.at("inside_training_box").get<bool>());
    // The model file written by --out predicts bit-identically to the stored model.
    const auto pf = run_lpbf({"surrogate", "predict", "--model", "depth.json", "--at", at, "--json"}, dir);
    ASSERT_EQ(pf.code, 0) << pf.err;
    EXPECT_EQ(nlohmann::json::parse(pf.out).at(0).at("mean").get<double>(), j.at("mean").get<double>());
  }
}

TEST(SurrogateCli, QuadraticFitAndMapWithDepthAndWidthModels) {
  const auto dir = tiny_campaign("surrogate-map");
  const auto d = run_lpbf({"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "power_W,speed_m_per_s", "--response",
                           "melt_pool.depth_m", "--no-sobol"},
                          dir);
  ASSERT_EQ(d.code, 0) << d.err;
  const auto w = run_lpbf({"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "laser.power_W,laser.speed_m_per_s",
                           "--response", "melt_pool.width_m", "--kind", "quadratic", "--no-sobol"},
                          dir);
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_EQ(count(dir / "t.db", "SELECT count(*) FROM surrogate WHERE kind = 'quadratic' AND response = 'melt_pool.width_m'"), 1);
  const auto m = run_lpbf({"surrogate", "map", "--db", "t.db", "--model", model_id(d.out), "--model", model_id(w.out), "--grid", "5x4",
                           "--out", "map.csv", "--points", "pts.csv"},
                          dir);
  ASSERT_EQ(m.code, 0) << m.err;
  std::istringstream csv(read(dir / "map.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "laser.power_W,laser.speed_m_per_s,melt_pool.depth_m,melt_pool.depth_m_sd,melt_pool.width_m,melt_pool.width_m_sd");
  int n = 0;
  while (std::getline(csv, line)) {
    ++n;
    double P = 0, v = 0, depth = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &P, &v, &depth), 3) << line;
    EXPECT_GE(P, 100.0);
    EXPECT_LE(P, 250.0);
    EXPECT_NEAR(depth, fake_depth_m(P, v), 0.02 * fake_depth_m(P, v)) << line;  // grid corners are training points
  }
  EXPECT_EQ(n, 20);
  const auto pts = read(dir / "pts.csv");
  EXPECT_EQ(std::count(pts.begin(), pts.end(), '\n'), 17) << pts;
  EXPECT_NE(pts.find(",keyhole"), std::string::npos) << pts;  // the solver's regime (fake: D/W = 2/3), from the database
}

TEST(SurrogateCli, BadRequestsNameWhatIsWrong) {
  const auto dir = tiny_campaign("surrogate-bad");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"surrogate", "fit", "--db", "t.db", "--campaign", "nope", "--inputs", "laser.power_W", "--response", "melt_depth_m"},
       "no campaign 'nope' (campaigns: tiny)"},
      {{"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "laser.pwr_W", "--response", "melt_depth_m"},
       "input 'laser.pwr_W' is not a scene key"},
      {{"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "laser.power_W", "--response", "depth"},
       "response 'depth' is neither"},
      {{"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "laser.power_W", "--response", "melt_pool.dept_m"},
       "no finished case with a finite melt_pool.dept_m"},
      {{"surrogate", "predict", "--db", "t.db", "--model", "7", "--at", "laser.power_W=1"}, "no surrogate"},
  };
  for (const auto& [args, expected] : cases) {
    const auto r = run_lpbf(args, dir);
    EXPECT_EQ(r.code, 2) << args[1];
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
  }
  const auto fit = run_lpbf({"surrogate", "fit", "--db", "t.db", "--campaign", "tiny", "--inputs", "laser.power_W,laser.speed_m_per_s",
                             "--response", "melt_depth_m", "--no-sobol"},
                            dir);
  ASSERT_EQ(fit.code, 0) << fit.err;
  const auto r = run_lpbf({"surrogate", "predict", "--db", "t.db", "--model", model_id(fit.out), "--at", "laser.power_W=150"}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("needs laser.speed_m_per_s"), std::string::npos) << r.err;
}

}  // namespace
