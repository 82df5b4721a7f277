// End to end through `lpbf calibrate`: synthetic recovery (widths simulated at absorptivity
// 0.42 by the Rosenthal stand-in solver (tests/campaign/fake_solver.sh with
// FAKE_SOLVER_MODEL=rosenthal), fitted from 0.30 in [0.15, 0.85]) in both modes, every solver case stored by the
// campaign engine, a rerun replayed from the database, bad data rejected before anything runs.
#include <fmt/core.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/campaign/calibrate/rosenthal.hpp"
#include "tests/campaign/helpers.hpp"

namespace {

using namespace lpbf::campaign::test;
using lpbf::calibrate::testing::rosenthal_half_width_m;

const std::vector<std::pair<std::string, std::string>> kEnv = {{"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_MODEL", "rosenthal"}};

// Three process points of the Dilip et al. 2017 table, widths simulated at absorptivity 0.42.
void write_problem(const fs::path& dir, const std::string& mode, const std::string& bounds = "[0.15, 0.85]") {
  write_scene(dir);
  std::string csv = "row,power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n";
  int row = 0;
  for (const auto& [P, v_mm_s] : {std::pair{50.0, 500.0}, std::pair{150.0, 500.0}, std::pair{195.0, 1000.0}})
    csv += fmt::format("{},{},{},{:.17g},5\n", ++row, P, v_mm_s, 2e6 * rosenthal_half_width_m({0.42, P, v_mm_s * 1e-3}));
  write(dir / "data.csv", csv);
  write(dir / "calib.toml", "[calibration]\nname = \"synthetic\"\nscene = \"scene.toml\"\ndata = \"data.csv\"\nmode = \"" + mode +
                                "\"\nalgorithm = \"bobyqa\"\nxtol = 1e-5\n"
                                "[[calibration.parameter]]\nkey = \"material.absorptivity\"\nstart = 0.30\nbounds = " + bounds + "\n"
                                "[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
                                "[[calibration.input]]\ncolumn = \"scan_speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
                                "[[calibration.target]]\ncolumn = \"melt_pool_width_um\"\nquantity = \"melt_pool.width_m\"\n"
                                "scale = 1e-6\nsd_column = \"read_uncertainty_um\"\n");
}

nlohmann::json calibrate(const fs::path& dir, const std::string& out, std::string* stdout_text = nullptr) {
  const auto r = run_lpbf({"calibrate", "calib.toml", "--db", "c.db", "--out", out, "--jobs", "2"}, dir, kEnv);
  EXPECT_EQ(r.code, 0) << r.err << r.out;
  if (stdout_text) *stdout_text = r.out;
  return nlohmann::json::parse(read(dir / out));
}

struct Recovery {
  fs::path dir;
  nlohmann::json result;
  double absorptivity = 0;
  std::string text;
};

// A calibration of `mode` in a fresh directory; the recovered value is recorded in the test XML.
Recovery recover(const std::string& name, const std::string& mode) {
  Recovery r;
  r.dir = scratch(name);
  write_problem(r.dir, mode);
  r.result = calibrate(r.dir, "calib.json", &r.text);
  r.absorptivity = r.result.at("parameters").at("material.absorptivity").get<double>();
  ::testing::Test::RecordProperty("absorptivity", fmt::format("{:.6f}", r.absorptivity));
  ::testing::Test::RecordProperty("solver_evaluations", r.result.at("runs").at("solver_evaluations").get<int>());
  return r;
}

TEST(CalibrateCli, DirectModeRecoversAbsorptivityAndARerunReplaysFromTheDatabase) {
  auto [dir, j, a, text] = recover("calibrate-direct", "direct");
  EXPECT_NEAR(a, 0.42, 1e-4) << text;
  EXPECT_LT(j.at("chi2").get<double>(), 1e-3);
  EXPECT_GT(j.at("uncertainty").at("parameters").at("material.absorptivity").at("sd").get<double>(), 0.0);
  EXPECT_EQ(j.at("residuals").size(), 3u);
  EXPECT_NE(text.find("residuals"), std::string::npos);
  const auto db = dir / "c.db";
  const long cases = count(db, "SELECT count(*) FROM results");
  EXPECT_EQ(cases, j.at("runs").at("solver_cases").get<long>());
  EXPECT_EQ(count(db, "SELECT count(*) FROM calibration WHERE status = 'done' AND mode = 'direct'"), 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM calib_eval WHERE on_surrogate = 0 AND json_array_length(case_ids_json) = 3"),
            count(db, "SELECT count(*) FROM calib_eval"));
  // Every case is a point of the calibration's campaign, and was solved once.
  EXPECT_EQ(count(db, "SELECT count(DISTINCT p.case_id) FROM point p JOIN campaign k USING (campaign_id) WHERE k.name LIKE 'calibration:synthetic:%'"),
            cases);
  const long attempts = count(db, "SELECT count(*) FROM attempt");
  EXPECT_EQ(attempts, cases);

  // The same command again: the deterministic optimiser asks for the same points, all stored.
  const auto again = calibrate(dir, "again.json", &text);
  EXPECT_EQ(again.at("parameters"), j.at("parameters"));
  EXPECT_EQ(again.at("runs").at("solver_cases_run_now").get<int>(), 0) << text;
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt"), attempts);
  EXPECT_EQ(count(db, "SELECT count(*) FROM calibration WHERE status = 'done'"), 2);
}

TEST(CalibrateCli, SurrogateModeRecoversAbsorptivityInAFewSolverEvaluations) {
  const auto [dir, j, a, text] = recover("calibrate-surrogate", "surrogate");
  EXPECT_NEAR(a, 0.42, 1e-3) << text;
  EXPECT_GE(j.at("runs").at("rounds").get<int>(), 1);
  EXPECT_LE(j.at("runs").at("solver_evaluations").get<int>(), 12) << text;  // 4 n + 2 design points + a few rounds
  const auto db = dir / "c.db";
  EXPECT_GE(count(db, "SELECT count(*) FROM calib_eval WHERE on_surrogate = 1"), 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM calib_eval WHERE on_surrogate = 0"), j.at("runs").at("solver_evaluations").get<long>());
}

TEST(CalibrateCli, ABestValueOnABoundIsFlaggedNotPassedOffAsConverged) {
  // The widths were simulated at 0.42, the bounds stop at 0.35: both modes end on the upper
  // bound, and the result says so (at_bound, a warning in the JSON and in the printed summary).
  // The fit inside the bounds is unflagged (the recoveries above).
  for (const std::string mode : {"direct", "surrogate"}) {
    const auto dir = scratch("calibrate-bound-" + mode);
    write_problem(dir, mode, "[0.15, 0.35]");
    std::string text;
    const auto j = calibrate(dir, "calib.json", &text);
    const double a = j.at("parameters").at("material.absorptivity").get<double>();
    EXPECT_NEAR(a, 0.35, 0.35e-3) << mode << text;
    EXPECT_EQ(j.at("uncertainty").at("parameters").at("material.absorptivity").at("at_bound"), "upper") << mode;
    ASSERT_EQ(j.at("warnings").size(), 1u) << mode;
    EXPECT_NE(j.at("warnings")[0].get<std::string>().find("its upper bound"), std::string::npos) << mode;
    EXPECT_NE(text.find("WARNING: material.absorptivity"), std::string::npos) << mode << text;
  }
  const auto inside = recover("calibrate-inside", "direct");
  EXPECT_TRUE(inside.result.at("uncertainty").at("parameters").at("material.absorptivity").at("at_bound").is_null());
  EXPECT_TRUE(inside.result.at("warnings").empty());
}

TEST(CalibrateCli, FitOnOneSpeedPredictsTheLeftOutRowsAndStoresThem) {
  // Calibrate on the 500 mm/s rows only, predict the 1000 mm/s row with the fitted value: the
  // stand-in solver is the model the data came from, so the prediction is exact at 0.42 and
  // off by the absorptivity error elsewhere.
  const auto dir = scratch("calibrate-predict");
  write_problem(dir, "direct");
  write(dir / "calib.toml", read(dir / "calib.toml") + "[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nequals = 500\n");
  const auto r = run_lpbf({"calibrate", "calib.toml", "--db", "c.db", "--out", "calib.json", "--jobs", "2", "--predict-left-out"},
                          dir, kEnv);
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(read(dir / "calib.json"));
  EXPECT_NEAR(j.at("parameters").at("material.absorptivity").get<double>(), 0.42, 1e-4) << r.out;
  EXPECT_EQ(j.at("residuals").size(), 2u);
  const auto& pr = j.at("prediction");
  ASSERT_EQ(pr.at("rows").size(), 1u);
  const auto& row = pr.at("rows")[0];
  EXPECT_EQ(row.at("line").get<int>(), 4);
  EXPECT_EQ(row.at("inputs").at("scan_speed_mm_s").get<double>(), 1000.0);
  EXPECT_NEAR(row.at("simulated").get<double>(), 2e6 * rosenthal_half_width_m({0.42, 195.0, 1.0}), 1e-3 * row.at("measured").get<double>());
  EXPECT_LT(std::abs(row.at("rel_error").get<double>()), 1e-3);
  EXPECT_NEAR(pr.at("mean_abs_rel_error").get<double>(), std::abs(row.at("rel_error").get<double>()), 1e-15);
  EXPECT_EQ(pr.at("solver_cases_run_now").get<int>(), 1);
  EXPECT_NE(r.out.find("prediction of the 1 measured row(s) left out"), std::string::npos) << r.out;
  // Stored: the case in the calibration's campaign, the prediction in the calibration record.
  const auto db = dir / "c.db";
  EXPECT_EQ(count(db, "SELECT count(*) FROM results"), j.at("runs").at("solver_cases").get<long>() + 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM calibration WHERE json_extract(result_json, '$.prediction.simulated_rows') = 1"), 1);

  // Without a filter there is nothing to predict: said, and the fit is unchanged.
  const auto plain = scratch("calibrate-predict-none");
  write_problem(plain, "direct");
  const auto q = run_lpbf({"calibrate", "calib.toml", "--db", "c.db", "--jobs", "2", "--predict-left-out"}, plain, kEnv);
  ASSERT_EQ(q.code, 0) << q.err;
  EXPECT_NE(q.out.find("nothing to predict"), std::string::npos) << q.out;
}

TEST(CalibrateCli, BadDataIsRejectedNamingFileRowAndColumnBeforeAnythingRuns) {
  const auto dir = scratch("calibrate-bad");
  write_problem(dir, "direct");
  auto csv = read(dir / "data.csv");
  csv.replace(csv.find("\n2,150,500,") + 11, 3, "abc");
  write(dir / "data.csv", csv);
  const auto r = run_lpbf({"calibrate", "calib.toml", "--db", "c.db"}, dir, kEnv);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("data.csv:3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("melt_pool_width_um"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c.db"));
}

}  // namespace
