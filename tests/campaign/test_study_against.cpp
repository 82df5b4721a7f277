// `lpbf study accuracy SCENE --against DATA.toml`: every (rung, spacing) at every measured row,
// reported against the measurements. With the fake solver (FAKE_SOLVER_ORDER=2: width and depth
// are known closed forms of power, speed, spacing and rung) the mean relative errors are
// computed here by hand and compared; empty measured cells are skipped and counted; a rerun
// starts no case; bad data maps are refused with exit 2 naming the file and key. One run of
// the real solver's analytic rung on two Dilip et al. 2017 rows closes the loop.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "campaign/study_against.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign::test;
using nlohmann::json;

namespace {

const char* kData =
    "power_W,speed_mm_s,width_um,depth_um\n"
    "100,600,40,25\n"
    "150,800,50,\n"      // depth not measured: compared on width only
    "200,1000,,\n"       // nothing measured: the row is skipped, no case runs
    "120,500,45,30\n";

const char* kMapHead =
    "[calibration]\ndata = \"data.csv\"\nset = [\"material.absorptivity=0.4\"]\n";
const char* kMapEntries =
    "[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
    "[[calibration.input]]\ncolumn = \"speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
    "[[calibration.target]]\ncolumn = \"width_um\"\nquantity = \"melt_pool.width_m\"\nscale = 1e-6\n"
    "[[calibration.target]]\ncolumn = \"depth_um\"\nquantity = \"melt_pool.depth_m\"\nscale = 1e-6\n";

// tests/campaign/fake_solver.sh with FAKE_SOLVER_ORDER=2: width = 3e-7 P / sqrt(v), depth =
// 2e-7 P / sqrt(v), both x (1 + 0.2 (p / 10 um)^2) (1 + 0.01 (5 - modules)).
double fake(double coefficient, double P, double v, double p, int modules) {
  return coefficient * P / std::sqrt(v) * (1.0 + 0.2 * std::pow(p / 10e-6, 2.0)) * (1.0 + 0.01 * (5 - modules));
}

struct Row {
  double P, v, width_um, depth_um;  // depth_um < 0: empty cell
};
const std::vector<Row> kRows = {{100, 0.6, 40, 25}, {150, 0.8, 50, -1}, {120, 0.5, 45, 30}};

const std::vector<std::pair<std::string, std::string>> env_for(const fs::path& dir) {
  return {{"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_ORDER", "2"}, {"FAKE_SOLVER_LOG", (dir / "log.txt").string()}};
}

long starts(const fs::path& log_file) {
  const auto log = read(log_file);
  long n = 0;
  for (auto pos = log.find("start"); pos != std::string::npos; pos = log.find("start", pos + 1)) ++n;
  return n;
}

}  // namespace

TEST(StudyAgainst, MeanRelativeErrorAgainstMeasurementsEmptyCellsAndResume) {
  const auto dir = scratch("study-against");
  write_scene(dir);
  write(dir / "data.csv", kData);
  write(dir / "data.toml", std::string(kMapHead) + kMapEntries);
  const auto env = env_for(dir);
  const std::vector<std::string> args = {"study", "accuracy", "scene.toml", "--against", "data.toml", "--db", "s.db",
                                         "--rungs", "0,1,2", "--spacings", "10e-6,5e-6", "--format", "json", "-q"};
  const auto r = run_lpbf(args, dir, env);
  ASSERT_EQ(r.code, 0) << r.err;
  // The warnings name the empty cells, like `lpbf calibrate`.
  EXPECT_NE(r.err.find("data.csv:3: empty target cell in column 'depth_um'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("data.csv:4: empty target cell"), std::string::npos) << r.err;
  const json rep = json::parse(r.out);
  // 3 measured rows (the empty one skipped) x (rung 0 once + rungs 1, 2 at two spacings).
  EXPECT_EQ(rep["against"]["rows"], 3);
  EXPECT_EQ(rep["against"]["rows_in_file"], 4);
  EXPECT_EQ(count(dir / "s.db", "SELECT count(*) FROM result"), 15);
  EXPECT_EQ(starts(dir / "log.txt"), 15);
  ASSERT_EQ(rep["rows"].size(), 5u);
  EXPECT_EQ(rep["set"], json({"material.absorptivity=0.4"}));
  EXPECT_EQ(rep["reference"]["rung"], 2);
  EXPECT_DOUBLE_EQ(rep["reference"]["spacing_m"].get<double>(), 5e-6);

  for (const auto& row : rep["rows"]) {
    const int rung = row["rung"];
    const int modules = rung == 2 ? 5 : 1;
    // Rung 0 runs at the finest spacing (the fake solver, unlike the analytic one, reads it).
    const double p = rung == 0 ? 5e-6 : row["spacing_m"].get<double>();
    ASSERT_EQ(row["data_rows"].size(), 3u);
    EXPECT_EQ(row["cases"], 3);
    EXPECT_EQ(row["cases_ok"], 3);
    EXPECT_TRUE(row["wall_s"].is_number());
    // By hand: mean over rows of |sim - measured| / measured, width on 3 rows, depth on 2.
    double width_err = 0, width_bias = 0, depth_err = 0;
    for (const auto& m : kRows) {
      const double w = fake(3e-7, m.P, m.v, p, modules) * 1e6;
      width_err += std::abs(w - m.width_um) / m.width_um / 3.0;
      width_bias += (w - m.width_um) / m.width_um / 3.0;
      if (m.depth_um > 0) depth_err += std::abs(fake(2e-7, m.P, m.v, p, modules) * 1e6 - m.depth_um) / m.depth_um / 2.0;
    }
    const auto& width = row["measured_error"][0];
    const auto& depth = row["measured_error"][1];
    EXPECT_EQ(width["column"], "width_um");
    EXPECT_EQ(width["quantity"], "melt_pool.width_m");
    EXPECT_NEAR(width["mean_rel_error"].get<double>(), width_err, 1e-12) << rung << " " << p;
    EXPECT_NEAR(width["mean_signed_rel_error"].get<double>(), width_bias, 1e-12) << rung << " " << p;
    EXPECT_NEAR(depth["mean_rel_error"].get<double>(), depth_err, 1e-12) << rung << " " << p;
    EXPECT_EQ(width["rows_used"], 3);
    EXPECT_EQ(width["rows_empty"], 1);
    EXPECT_EQ(depth["rows_used"], 2);
    EXPECT_EQ(depth["rows_empty"], 2);
    EXPECT_EQ(width["rows_no_value"], 0);
    // Against the finest run of the fullest rung at the same row: the fake's factor ratio.
    const double ref_error = (1.0 + 0.2 * std::pow(p / 10e-6, 2.0)) * (1.0 + 0.01 * (5 - modules)) / 1.05 - 1.0;
    EXPECT_NEAR(row["error_vs_reference"]["melt_pool.width_m"].get<double>(), std::abs(ref_error), 1e-12);
    for (const auto& d : row["data_rows"])
      EXPECT_NEAR(d["error"]["melt_pool.depth_m"].get<double>(), ref_error, 1e-12) << d.dump();
    // Each row's case ran at its own power and speed (the fake's max_T = 1900 + 5 P).
    for (std::size_t i = 0; i < kRows.size(); ++i)
      EXPECT_DOUBLE_EQ(row["data_rows"][i]["values"]["melt_pool.max_T_K"].get<double>(), 1900 + 5 * kRows[i].P);
  }

  // Resume: nothing starts again, the same report comes back.
  const auto again = run_lpbf(args, dir, env);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(starts(dir / "log.txt"), 15);
  EXPECT_EQ(json::parse(again.out)["rows"], rep["rows"]);

  // Table and CSV from the database alone.
  auto table_args = args;
  table_args[table_args.size() - 2] = "table";
  table_args.push_back("--report-only");
  const auto table = run_lpbf(table_args, dir, env);
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("3 measured row(s)"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("width_um -> melt_pool.width_m"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("n=2 e=2"), std::string::npos) << table.out;
  auto csv_args = table_args;
  csv_args[csv_args.size() - 3] = "csv";
  const auto csv = run_lpbf(csv_args, dir, env);
  ASSERT_EQ(csv.code, 0) << csv.err;
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 6);
  EXPECT_NE(csv.out.find("measured_error.width_um"), std::string::npos);
  EXPECT_EQ(starts(dir / "log.txt"), 15);

  // A changed data file is a new campaign in the same database, sharing the cases it can.
  write(dir / "data.csv", "power_W,speed_mm_s,width_um,depth_um\n100,600,40,25\n");
  const auto fewer = run_lpbf(args, dir, env);
  ASSERT_EQ(fewer.code, 0) << fewer.err;
  EXPECT_EQ(json::parse(fewer.out)["rows"][0]["data_rows"].size(), 1u);
  EXPECT_EQ(starts(dir / "log.txt"), 15);
  EXPECT_EQ(count(dir / "s.db", "SELECT count(*) FROM campaign"), 2);
}

TEST(StudyAgainst, BadDataMapsAreRefusedNamingFileAndKey) {
  const auto dir = scratch("study-against-bad");
  write_scene(dir);
  write(dir / "data.csv", kData);
  const auto env = env_for(dir);
  const auto refused = [&](const std::string& map, const std::vector<std::string>& expect, const std::vector<std::string>& extra = {}) {
    write(dir / "bad.toml", map);
    std::vector<std::string> args = {"study", "accuracy", "scene.toml", "--against", "bad.toml", "--db", "b.db", "--rungs", "1", "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_lpbf(args, dir, env);
    EXPECT_EQ(r.code, 2) << map;
    for (const auto& e : expect) EXPECT_NE(r.err.find(e), std::string::npos) << "expected '" << e << "' in: " << r.err;
  };
  // Parameters are a calibration's: refused, naming the line and what to do instead.
  refused(std::string(kMapHead) + kMapEntries +
              "[[calibration.parameter]]\nkey = \"material.absorptivity\"\nstart = 0.3\nbounds = [0.1, 0.5]\n",
          {"bad.toml:19", "calibration.parameter", "set = ["});
  refused(std::string(kMapHead) + "scene = \"scene.toml\"\n" + kMapEntries, {"bad.toml:4", "calibration.scene"});
  refused(std::string(kMapHead) + "mode = \"surrogate\"\n" + kMapEntries, {"bad.toml:4", "calibration.mode"});
  // An unknown column, with the closest one.
  std::string typo = std::string(kMapHead) + kMapEntries;
  typo.replace(typo.find("column = \"depth_um\""), 19, "column = \"dpeth_um\"");
  refused(typo, {"bad.toml:15", "no column 'dpeth_um'", "did you mean 'depth_um'"});
  // A missing data file, and a missing map.
  std::string missing = std::string(kMapHead) + kMapEntries;
  missing.replace(missing.find("data.csv"), 8, "nope.csv");
  refused(missing, {"nope.csv", "not found"});
  {
    const auto r = run_lpbf({"study", "accuracy", "scene.toml", "--against", "absent.toml", "--db", "b.db", "-q"}, dir, env);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("absent.toml"), std::string::npos) << r.err;
  }
  // A key that is not a key, a target without its quantity, a set of a per-row input.
  refused(std::string(kMapHead) + "sead = 3\n" + kMapEntries, {"bad.toml:4", "unknown key 'calibration.sead'"});
  refused(std::string(kMapHead) + kMapEntries + "[[calibration.target]]\ncolumn = \"width_um\"\n",
          {"bad.toml:19", "missing required key 'quantity'"});
  refused(std::string(kMapHead) + kMapEntries, {"--set", "laser.power_W", "power_W"}, {"--set", "laser.power_W=90"});
  // A measured 0 has no relative error.
  write(dir / "zero.csv", "power_W,speed_mm_s,width_um,depth_um\n100,600,0,25\n");
  std::string zero = std::string(kMapHead) + kMapEntries;
  zero.replace(zero.find("data.csv"), 8, "zero.csv");
  refused(zero, {"zero.csv:2", "width_um", "relative error"});
  EXPECT_FALSE(fs::exists(dir / "b.db"));  // nothing was stored
  EXPECT_FALSE(fs::exists(dir / "log.txt"));  // nothing ran
}

TEST(StudyAgainst, AnalyticRungOnTwoDilipRowsWithTheRealSolver) {
  const auto dir = scratch("study-against-real");
  const std::string data = std::string(LPBF_DATA_DIR) + "/ti64_meltpool_dilip2017_calibration.csv";
  // The 100 W rows of Dilip et al. 2017 (500 and 1000 mm/s; widths 118 and 75 um, depths 45, 24).
  write(dir / "dilip.toml", "[calibration]\ndata = \"" + data +
                                "\"\nset = [\"material.absorptivity=0.32\", \"laser.spot_diameter_m=149e-6\"]\n"
                                "[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
                                "[[calibration.input]]\ncolumn = \"scan_speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
                                "[[calibration.target]]\ncolumn = \"melt_pool_width_um\"\nquantity = \"melt_pool.width_m\"\nscale = 1e-6\n"
                                "[[calibration.target]]\ncolumn = \"melt_pool_depth_um\"\nquantity = \"melt_pool.depth_m\"\nscale = 1e-6\n"
                                "[[calibration.filter]]\ncolumn = \"power_W\"\nequals = 100\n");
  const std::string scene = std::string(LPBF_SOURCE_DIR) + "/designs/dilip2017-track.toml";
  const auto r = run_lpbf({"study", "accuracy", scene, "--against", "dilip.toml", "--db", "d.db", "--rungs", "0", "--format", "json", "-q"},
                          dir, {{"OMP_WAIT_POLICY", "passive"}});
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  EXPECT_EQ(rep["against"]["rows"], 2);
  EXPECT_EQ(rep["against"]["filtered_out"].size(), 6u);
  ASSERT_EQ(rep["rows"].size(), 1u);
  const auto& row = rep["rows"][0];
  ASSERT_EQ(row["cases_ok"], 2) << row.dump(2);
  const auto& d = row["data_rows"];
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0]["settings"]["laser.speed_m_per_s"], 0.5);
  EXPECT_EQ(d[1]["settings"]["laser.speed_m_per_s"], 1.0);
  const double w500 = d[0]["values"]["melt_pool.width_m"], w1000 = d[1]["values"]["melt_pool.width_m"];
  const double d500 = d[0]["values"]["melt_pool.depth_m"], d1000 = d[1]["values"]["melt_pool.depth_m"];
  // Eagar-Tsai: a slower track is wider and deeper; a pool narrower than the 149 um spot but
  // not vanishing at 32 W absorbed.
  EXPECT_GT(w500, w1000);
  EXPECT_GT(d500, d1000);
  EXPECT_GT(w1000, 20e-6);
  EXPECT_LT(w500, 300e-6);
  // The reported mean relative errors are the measured values' (typed from the CSV).
  EXPECT_NEAR(row["measured_error"][0]["mean_rel_error"].get<double>(),
              0.5 * (std::abs(w500 * 1e6 - 118) / 118 + std::abs(w1000 * 1e6 - 75) / 75), 1e-12);
  EXPECT_NEAR(row["measured_error"][1]["mean_rel_error"].get<double>(),
              0.5 * (std::abs(d500 * 1e6 - 45) / 45 + std::abs(d1000 * 1e6 - 24) / 24), 1e-12);
  // The analytic rung: no particle, no step (its cost is in the row's wall_s, not asserted here).
  EXPECT_EQ(row["particles"], 0);
  EXPECT_EQ(row["steps"], 0);
}

// The shipped data maps (designs/against-*.toml, the accuracy-study tables of docs/accuracy.md) read and
// select the rows docs/accuracy.md quotes.
TEST(StudyAgainst, ShippedDataMapsLoad) {
  const fs::path designs = fs::path(LPBF_SOURCE_DIR) / "designs";
  int maps = 0;
  for (const auto& entry : fs::directory_iterator(designs)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("against-", 0) != 0 || entry.path().extension() != ".toml") continue;
    lpbf::campaign::StudyRequest req;
    const auto m = lpbf::campaign::load_measured_study(entry.path(), req);
    EXPECT_FALSE(req.row_settings.empty()) << name;
    EXPECT_FALSE(req.sets.empty()) << name << ": the calibrated values";
    if (name == "against-dilip2017.toml") {
      EXPECT_EQ(m.problem.rows.size(), 8u);
      EXPECT_EQ(m.problem.observations.size(), 16u);  // width and depth in every row
    }
    if (name == "against-cunningham2019.toml") EXPECT_EQ(m.problem.rows.size(), 2u);
    ++maps;
  }
  EXPECT_EQ(maps, 2);
}
