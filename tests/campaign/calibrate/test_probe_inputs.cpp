// The input files of a calibration (and every other text reader) on hostile input: files saved
// with a UTF-8 byte-order mark, a `data` path that is a directory, missing or unreadable, and
// data rows whose target cell is empty (reported per row, or refused with on_missing = "error").
#include <fmt/core.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <functional>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/calibrate/measured_data.hpp"
#include "campaign/calibrate/observations.hpp"
#include "campaign/design.hpp"
#include "tests/campaign/calibrate/rosenthal.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/temperature_history.hpp"
#include "tests/campaign/helpers.hpp"

namespace {

using namespace lpbf::campaign::test;
using lpbf::calibrate::testing::rosenthal_half_width_m;

const std::string kBom = "\xEF\xBB\xBF";
const std::vector<std::pair<std::string, std::string>> kEnv = {{"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_MODEL", "rosenthal"}};

// Measured rows of (power W, speed mm/s); a width of "" leaves the target cell empty.
struct Row {
  double power_W, speed_mm_s;
  std::string width_um = "auto";  // "auto": simulated at absorptivity 0.42
};

std::string data_csv(const std::vector<Row>& rows) {
  std::string csv = "power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n";
  for (const auto& r : rows) {
    const std::string w = r.width_um != "auto" ? r.width_um
                                               : fmt::format("{:.17g}", 2e6 * rosenthal_half_width_m({0.42, r.power_W, r.speed_mm_s * 1e-3}));
    csv += fmt::format("{},{},{},5\n", r.power_W, r.speed_mm_s, w);
  }
  return csv;
}

// A direct-mode calibration of the absorptivity on the width column of `data` (a path
// relative to dir), with `extra` lines in [calibration].
std::string calibration_toml(const std::string& data, const std::string& extra = "") {
  return "[calibration]\nname = \"probe\"\nscene = \"scene.toml\"\ndata = \"" + data +
         "\"\nmode = \"direct\"\nmax_evaluations = 6\n" + extra +
         "[[calibration.parameter]]\nkey = \"material.absorptivity\"\nstart = 0.30\nbounds = [0.15, 0.85]\n"
         "[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
         "[[calibration.input]]\ncolumn = \"scan_speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
         "[[calibration.target]]\ncolumn = \"melt_pool_width_um\"\nquantity = \"melt_pool.width_m\"\n"
         "scale = 1e-6\nsd_column = \"read_uncertainty_um\"\n";
}

fs::path problem(const std::string& name, const std::string& calibration, const std::string& csv) {
  const auto dir = scratch(name);
  write_scene(dir);
  write(dir / "calib.toml", calibration);
  if (!csv.empty()) write(dir / "data.csv", csv);
  return dir;
}

RunResult calibrate(const fs::path& dir, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"calibrate", "calib.toml", "--db", "c.db"};
  args.insert(args.end(), extra.begin(), extra.end());
  return run_lpbf(args, dir, kEnv);
}

void expect_refused_untouched(const RunResult& r, const fs::path& dir, const std::string& needle, const std::string& what) {
  EXPECT_EQ(r.code, 2) << what << "\n" << r.out << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << what << ": expected '" << needle << "' in\n" << r.err;
  EXPECT_FALSE(fs::exists(dir / "c.db")) << what;
}

const std::vector<Row> kThreeRows = {{50, 500}, {150, 500}, {195, 1000}};

}  // namespace

TEST(Probe19, Item21_EveryTextReaderAcceptsAUtf8ByteOrderMark) {
  const auto dir = scratch("probe19-21-bom-readers");
  // Scene TOML.
  write(dir / "scene.toml", kBom + "[laser]\npower_W = 123.0\n");
  EXPECT_EQ(lpbf::io::scene_value(lpbf::io::load_scene(dir / "scene.toml"), "laser.power_W").get<double>(), 123.0);
  // Design TOML, and the --points / [sampling] points CSV: the BOM is not part of the first column's key.
  write(dir / "points.csv", kBom + "laser.power_W,laser.speed_m_per_s\n150,0.8\n");
  const auto points = lpbf::campaign::read_points_csv(dir / "points.csv");
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].at("laser.power_W").get<double>(), 150.0);
  write(dir / "design.toml", kBom + "[campaign]\nname = \"bom\"\nscene = \"scene.toml\"\n[[factor]]\nkey = \"laser.power_W\"\n"
                                    "levels = [100, 200]\n[sampling]\nmethod = \"grid\"\n");
  EXPECT_EQ(lpbf::campaign::load_design(dir / "design.toml").name, "bom");
  // Calibration TOML and measured-data CSV: the first column is found by its name.
  write(dir / "calib.toml", kBom + calibration_toml("data.csv"));
  EXPECT_EQ(lpbf::calibrate::load_calibration(dir / "calib.toml").name, "probe");
  write(dir / "data.csv", kBom + data_csv(kThreeRows));
  const auto table = lpbf::calibrate::MeasuredTable::read_csv(dir / "data.csv");
  EXPECT_EQ(table.columns().at(0), "power_W");
  EXPECT_NO_THROW((void)table.column("power_W", "test"));
}

TEST(Probe19, Item23_CalibrationDataThatIsADirectoryMissingOrUnreadableIsSaidSo) {
  {
    const auto dir = problem("probe19-23-data-dir", calibration_toml("measured"), "");
    fs::create_directories(dir / "measured");
    const auto r = calibrate(dir);
    expect_refused_untouched(r, dir, "is a directory", "data = directory");
    EXPECT_EQ(r.err.find("empty"), std::string::npos) << r.err;
  }
  {
    const auto dir = problem("probe19-23-data-missing", calibration_toml("nope.csv"), "");
    expect_refused_untouched(calibrate(dir), dir, "nope.csv: measured-data file not found", "data = missing file");
  }
  if (::geteuid() != 0) {  // root reads a mode-000 file anyway
    const auto dir = problem("probe19-23-data-unreadable", calibration_toml("data.csv"), data_csv(kThreeRows));
    fs::permissions(dir / "data.csv", fs::perms::none);
    expect_refused_untouched(calibrate(dir), dir, "cannot read the measured-data file", "data = unreadable file");
    fs::permissions(dir / "data.csv", fs::perms::owner_read | fs::perms::owner_write);
  }
}

TEST(Probe19, Item24_RowsWithAnEmptyTargetCellAreReportedPerRowAndInTheSummary) {
  // Line 3 has no width: skipped with a warning on stderr and in the result JSON; the fit runs on the others.
  const auto dir = problem("probe19-24-skip", calibration_toml("data.csv"),
                           data_csv({{50, 500}, {150, 500, ""}, {195, 1000}, {100, 500}}));
  const auto r = calibrate(dir, {"--out", "calib.json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("data.csv:3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("melt_pool_width_um"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("skipped"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(read(dir / "calib.json"));
  EXPECT_EQ(j.at("observations").get<int>(), 3);
  ASSERT_TRUE(j.contains("skipped_rows")) << j.dump(2);
  ASSERT_EQ(j.at("skipped_rows").size(), 1u) << j.dump(2);
  EXPECT_EQ(j.at("skipped_rows")[0].at("line").get<int>(), 3);
  EXPECT_EQ(j.at("skipped_rows")[0].at("empty_targets"), nlohmann::json::array({"melt_pool_width_um"}));
  // The stored record holds the same list.
  EXPECT_EQ(count(dir / "c.db", "SELECT json_array_length(result_json, '$.skipped_rows') FROM calibration"), 1);
}

TEST(Probe19, Item24_OnMissingErrorRefusesARowWithAnEmptyTargetCellBeforeAnythingRuns) {
  const auto csv = data_csv({{50, 500}, {150, 500, ""}, {195, 1000}});
  const auto dir = problem("probe19-24-error", calibration_toml("data.csv", "on_missing = \"error\"\n"), csv);
  expect_refused_untouched(calibrate(dir), dir, "data.csv:3", "on_missing = error");
  const auto r = calibrate(dir);
  EXPECT_NE(r.err.find("melt_pool_width_um"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("on_missing"), std::string::npos) << r.err;
  // A held-out row with an empty target is refused up front too when it is to be predicted.
  const auto held = problem("probe19-24-error-held",
                            calibration_toml("data.csv", "on_missing = \"error\"\n") +
                                "[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nequals = 500\n",
                            data_csv({{50, 500}, {150, 500}, {195, 1000, ""}}));
  expect_refused_untouched(calibrate(held, {"--predict-left-out"}), held, "data.csv:4", "on_missing = error, held-out row");
  // "skip" is the default, spelled out; anything else is refused naming the key's line.
  EXPECT_EQ(lpbf::calibrate::parse_calibration(calibration_toml("data.csv", "on_missing = \"skip\"\n"), "/c/calib.toml").name,
            "probe");
  try {
    (void)lpbf::calibrate::parse_calibration(calibration_toml("data.csv", "on_missing = \"ignore\"\n"), "/c/calib.toml");
    FAIL() << "on_missing = \"ignore\" accepted";
  } catch (const lpbf::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/c/calib.toml:7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"skip\" or \"error\""), std::string::npos) << e.what();
  }
}

TEST(Probe19, Item24_APartlyMeasuredRowIsUsedForItsOtherTargetsAndAHeldOutRowIsReportedWithThePrediction) {
  // Two targets; line 3 lacks the depth, line 4 both (and is left out by the filter), line 5 has both.
  const std::string toml = calibration_toml("data.csv") +
                           "[[calibration.target]]\ncolumn = \"depth_um\"\nquantity = \"melt_pool.depth_m\"\nscale = 1e-6\nsd = 5e-6\n"
                           "[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nequals = 500\n";
  const auto spec = lpbf::calibrate::parse_calibration(toml, "/c/calib.toml");
  const auto table = lpbf::calibrate::MeasuredTable::parse(
      "power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um,depth_um\n"
      "50,500,60,5,30\n150,500,110,5,\n195,1000,,5,\n100,500,90,5,40\n",
      "data.csv");
  const auto fitted = lpbf::calibrate::build_problem(spec, table);
  EXPECT_EQ(fitted.observations.size(), 5u);
  ASSERT_EQ(fitted.empty_targets.size(), 1u);
  EXPECT_EQ(fitted.empty_targets[0].line, 3);
  EXPECT_EQ(fitted.empty_targets[0].columns, std::vector<std::string>{"depth_um"});
  EXPECT_FALSE(fitted.empty_targets[0].row_skipped);
  const auto text = lpbf::calibrate::empty_target_warnings(fitted, table);
  EXPECT_NE(text.find("data.csv:3"), std::string::npos) << text;
  EXPECT_NE(text.find("used for its other targets"), std::string::npos) << text;
  const auto held = lpbf::calibrate::build_problem(spec, table, lpbf::calibrate::RowSet::LeftOut);
  ASSERT_EQ(held.empty_targets.size(), 1u);
  EXPECT_EQ(held.empty_targets[0].line, 4);
  EXPECT_TRUE(held.empty_targets[0].row_skipped);
  EXPECT_EQ(held.empty_targets[0].columns, (std::vector<std::string>{"melt_pool_width_um", "depth_um"}));
}

TEST(Probe19, Item23_EveryTextReaderSaysADirectoryIsADirectoryAndAMissingFileIsMissing) {
  const auto dir = scratch("probe19-23-readers");
  fs::create_directories(dir / "d");
  const std::vector<std::pair<std::string, std::function<void(const fs::path&)>>> readers = {
      {"scene file", [](const fs::path& p) { (void)lpbf::io::load_scene(p); }},
      {"design file", [](const fs::path& p) { (void)lpbf::campaign::load_design(p); }},
      {"points file", [](const fs::path& p) { (void)lpbf::campaign::read_points_csv(p); }},
      {"calibration file", [](const fs::path& p) { (void)lpbf::calibrate::load_calibration(p); }},
      {"measured-data file", [](const fs::path& p) { (void)lpbf::calibrate::MeasuredTable::read_csv(p); }},
      {"temperature history", [](const fs::path& p) { (void)lpbf::io::read_temperature_history(p); }},
  };
  for (const auto& [what, read_file] : readers)
    for (const auto& [path, says] : {std::pair{dir / "d", std::string("is a directory")}, std::pair{dir / "nope", std::string("not found")}}) {
      try {
        read_file(path);
        ADD_FAILURE() << what << " " << path << " was read";
      } catch (const lpbf::Error& e) {
        EXPECT_NE(std::string(e.what()).find(what + " " + says), std::string::npos) << e.what();
        EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
      }
    }
}
