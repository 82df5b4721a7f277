// `lpbf study accuracy`: Richardson extrapolation on synthetic series of known order, and the
// study as a campaign — report shape, the reference (finest spacing of the fullest rung), the
// relative errors and observed order through the whole engine (the fake solver's spacing
// series converges at a known order), resume without rerunning, and unavailable rungs refused.
#include <algorithm>
#include <cmath>
#include <optional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "campaign/richardson.hpp"
#include "campaign/study.hpp"
#include "solver/base/error.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using namespace lpbf::campaign::test;
using nlohmann::json;

namespace {

Convergence series(const double h[3], double (*f)(double)) {
  const std::optional<double> v[3] = {f(h[0]), f(h[1]), f(h[2])};
  return richardson(h, v);
}

}  // namespace

TEST(Richardson, RecoversTheOrderAndLimitOfUnevenlySpacedSeries) {
  // 5, 7.5, 10 um (ratios 1.5 and 1.33): f = 1 + 0.3 (h / 10 um)^2 -> p = 2, f0 = 1.
  const double h[3] = {5e-6, 7.5e-6, 10e-6};
  const auto c = series(h, [](double x) { return 1.0 + 0.3 * std::pow(x / 10e-6, 2.0); });
  EXPECT_EQ(c.behaviour, "monotone");
  ASSERT_TRUE(c.order && c.extrapolated && c.gci_fine);
  EXPECT_NEAR(*c.order, 2.0, 1e-9);
  EXPECT_NEAR(*c.extrapolated, 1.0, 1e-12);
  // GCI = 1.25 |f1 - f2| / |f1| / (1.5^2 - 1).
  const double f1 = 1.075, f2 = 1.0 + 0.3 * 0.5625;
  EXPECT_NEAR(*c.gci_fine, 1.25 * (f2 - f1) / f1 / (2.25 - 1.0), 1e-12);
  // Decreasing from below at order 1.3 with a constant ratio: p = ln(e32 / e21) / ln r.
  const double g[3] = {1e-6, 2e-6, 4e-6};
  const auto d = series(g, [](double x) { return 5.0 - 2.0 * std::pow(x / 1e-6, 1.3); });
  ASSERT_TRUE(d.order && d.extrapolated);
  EXPECT_NEAR(*d.order, 1.3, 1e-9);
  EXPECT_NEAR(*d.extrapolated, 5.0, 1e-11);
}

TEST(Richardson, NamesOscillatoryDivergentAndConvergedSeries) {
  const double h[3] = {5e-6, 7.5e-6, 10e-6};
  const std::optional<double> osc[3] = {1.0, 1.1, 1.05};
  EXPECT_EQ(richardson(h, osc).behaviour, "oscillatory");
  EXPECT_FALSE(richardson(h, osc).order);
  // Differences that grow as h shrinks: f = 1 + 0.1 (h / 10 um)^-1 has p = -1.
  const auto div = series(h, [](double x) { return 1.0 + 0.1 * 10e-6 / x; });
  EXPECT_EQ(div.behaviour, "divergent");
  ASSERT_TRUE(div.order);
  EXPECT_NEAR(*div.order, -1.0, 1e-9);
  EXPECT_FALSE(div.extrapolated);
  const std::optional<double> flat[3] = {2.0, 2.0, 2.0};
  EXPECT_EQ(richardson(h, flat).behaviour, "converged");
  // Two finest values equal to the last bit (a lattice-quantised extent): no order, not p = 50.
  const std::optional<double> repeated[3] = {225e-6, 225e-6 * (1 + 2e-16), 230e-6};
  EXPECT_EQ(richardson(h, repeated).behaviour, "undefined");
  EXPECT_FALSE(richardson(h, repeated).order);
  const std::optional<double> missing[3] = {2.0, std::nullopt, 2.1};
  EXPECT_EQ(richardson(h, missing).behaviour, "undefined");
  const double bad[3] = {10e-6, 7.5e-6, 5e-6};
  EXPECT_THROW(richardson(bad, flat), lpbf::Error);
}

TEST(StudyAccuracy, ReportShapeReferenceErrorsOrderAndResume) {
  const auto dir = scratch("study");
  write_scene(dir, "[physics]\nenable = [\"conduction\"]\n");
  const std::vector<std::pair<std::string, std::string>> env = {
      {"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_ORDER", "2"}, {"FAKE_SOLVER_LOG", (dir / "log.txt").string()}};
  const std::vector<std::string> args = {"study", "accuracy", "scene.toml", "--db", "s.db", "--rungs", "0,1,2",
                                         "--spacings", "5e-6,10e-6,7.5e-6", "--format", "json", "-q"};
  const auto r = run_lpbf(args, dir, env);
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  // Rung 0 once, rungs 1 and 2 at three spacings each.
  ASSERT_EQ(rep["rows"].size(), 7u);
  EXPECT_EQ(count(dir / "s.db", "SELECT count(*) FROM result"), 7);
  const auto& ref = rep["reference"];
  EXPECT_EQ(ref["rung"], 2);
  EXPECT_DOUBLE_EQ(ref["spacing_m"].get<double>(), 5e-6);
  // fake solver: width = 3e-7 P / sqrt(v) (1 + 0.2 (p / 10 um)^2) (1 + 0.01 (5 - modules)).
  const double w0 = 3e-7 * 100.0 / std::sqrt(0.6);
  EXPECT_NEAR(ref["values"]["melt_pool.width_m"].get<double>(), w0 * 1.05, 1e-12 * w0);
  const std::vector<std::string> keys = {"rung", "spacing_m", "wall_s", "cpu_s", "peak_rss_kb", "particles", "steps", "error"};
  const std::vector<std::string> quantities = {"melt_pool.width_m", "melt_pool.depth_m", "melt_pool.length_m",
                                               "melt_pool.max_T_K", "cooling_rate_K_per_s.median", "phases.melted.alpha_ms"};
  int reference_rows = 0;
  for (const auto& row : rep["rows"]) {
    for (const auto& k : keys) EXPECT_TRUE(row.contains(k)) << k;
    for (const auto& q : quantities) ASSERT_TRUE(row["error"].contains(q)) << q;
    EXPECT_EQ(row["status"], "ok");
    EXPECT_TRUE(row["wall_s"].is_number());
    EXPECT_GT(row["peak_rss_kb"].get<long>(), 0);
    const int rung = row["rung"];
    if (rung == 0) {
      EXPECT_TRUE(row["spacing_m"].is_null());
      continue;
    }
    const double p = row["spacing_m"];
    const double expect = (1.0 + 0.2 * std::pow(p / 10e-6, 2.0)) * (rung == 1 ? 1.04 : 1.0) / 1.05 - 1.0;
    EXPECT_NEAR(row["error"]["melt_pool.width_m"].get<double>(), expect, 1e-12) << rung << " " << p;
    EXPECT_NEAR(row["error"]["melt_pool.length_m"].get<double>(), expect, 1e-12) << rung << " " << p;
    EXPECT_DOUBLE_EQ(row["error"]["melt_pool.max_T_K"].get<double>(), 0.0);   // the fake's max_T ignores p
    if (rung == 2 && p == 5e-6) ++reference_rows;
  }
  EXPECT_EQ(reference_rows, 1);
  // The engine's spacing series converges at order 2 towards w0 (x 1.04 on rung 1).
  ASSERT_EQ(rep["convergence"].size(), 2u);
  for (const auto& c : rep["convergence"]) {
    const auto& w = c["quantities"]["melt_pool.width_m"];
    EXPECT_EQ(w["behaviour"], "monotone");
    EXPECT_NEAR(w["order"].get<double>(), 2.0, 1e-6);
    EXPECT_NEAR(w["extrapolated"].get<double>(), w0 * (c["rung"] == 1 ? 1.04 : 1.0), 1e-9 * w0);
    EXPECT_EQ(c["quantities"]["melt_pool.max_T_K"]["behaviour"], "converged");
  }
  // Resume: the second run starts no case and reports the same rows.
  const auto starts = [&] {
    const auto log = read(dir / "log.txt");
    long n = 0;
    for (auto pos = log.find("start"); pos != std::string::npos; pos = log.find("start", pos + 1)) ++n;
    return n;
  };
  EXPECT_EQ(starts(), 7);
  const auto again = run_lpbf(args, dir, env);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(starts(), 7);
  EXPECT_EQ(json::parse(again.out)["rows"], rep["rows"]);
  // The table and CSV (from the database alone, --report-only) carry the same rows.
  auto table_args = args;
  table_args[table_args.size() - 2] = "table";
  table_args.push_back("--report-only");
  const auto table = run_lpbf(table_args, dir, env);
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("reference: rung 2 at p = 5 um"), std::string::npos) << table.out;
  auto csv_args = table_args;
  csv_args[csv_args.size() - 3] = "csv";
  const auto csv = run_lpbf(csv_args, dir, env);
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 8);
  EXPECT_EQ(starts(), 7);
}

TEST(StudyAccuracy, RefusesRungsAndSpacingsItCannotRun) {
  const auto dir = scratch("study-bad");
  write_scene(dir);
  const std::vector<std::pair<std::string, std::string>> env = {{"LPBF_SOLVER", fake_solver()}};
  const bool rung3 = rung_unavailable(ladder_rung(3)).empty();
  if (!rung3) {
    const auto r = run_lpbf({"study", "accuracy", "scene.toml", "--db", "b.db", "--rungs", "1,3"}, dir, env);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("rung 3"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not available"), std::string::npos) << r.err;
  }
  const auto four = run_lpbf({"study", "accuracy", "scene.toml", "--db", "b.db", "--rungs", "4"}, dir, env);
  EXPECT_EQ(four.code, 2);
  EXPECT_NE(four.err.find("rung 4 does not exist"), std::string::npos) << four.err;
  const auto neg = run_lpbf({"study", "accuracy", "scene.toml", "--db", "b.db", "--spacings", "5e-6,-1e-6"}, dir, env);
  EXPECT_EQ(neg.code, 2);
  EXPECT_NE(neg.err.find("--spacings"), std::string::npos) << neg.err;
  EXPECT_FALSE(fs::exists(dir / "b.db"));   // nothing was stored
}
