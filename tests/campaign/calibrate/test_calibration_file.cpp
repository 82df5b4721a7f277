#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/calibrate/measured_data.hpp"
#include "campaign/calibrate/observations.hpp"
#include "campaign/calibrate/units.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "tests/support/scratch.hpp"

namespace lpbf::calibrate {
namespace {

using ::testing::HasSubstr;

const std::filesystem::path kDilip = std::filesystem::path(LPBF_SHARED_DATA_DIR) / "ti64_meltpool_dilip2017_calibration.csv";

// The DESIGN.md example, pointing at the real Dilip 2017 data file.
std::string design_example() {
  return "[calibration]\n"
         "name = \"dilip2017-absorptivity\"\n"
         "scene = \"single-track-bed.toml\"\n"
         "data = \"" + kDilip.string() + "\"\n"
         "mode = \"direct\"\n"
         "algorithm = \"bobyqa\"\n"
         "[[calibration.parameter]]\n"
         "key = \"material.absorptivity\"\n"
         "start = 0.30\n"
         "bounds = [0.1, 0.9]\n"
         "[[calibration.input]]\n"
         "column = \"power_W\"\n"
         "key = \"laser.power_W\"\n"
         "[[calibration.input]]\n"
         "column = \"scan_speed_mm_s\"\n"
         "key = \"laser.speed_m_per_s\"\n"
         "scale = 1e-3\n"
         "[[calibration.target]]\n"
         "column = \"melt_pool_width_um\"\n"
         "quantity = \"melt_pool.width_m\"\n"
         "scale = 1e-6\n"
         "sd_column = \"read_uncertainty_um\"\n";
}

// Expect parse_calibration (and, if it parses, building the problem on the Dilip data) to
// fail with a message containing every fragment.
void expect_rejected(const std::string& text, const std::vector<std::string>& fragments) {
  try {
    const CalibrationSpec s = parse_calibration(text, "/tmp/calib.toml");
    build_problem(s, MeasuredTable::read_csv(s.data));
    FAIL() << "accepted:\n" << text;
  } catch (const Error& e) {
    for (const auto& f : fragments) EXPECT_THAT(e.what(), HasSubstr(f));
  }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(CalibrationFile, DesignExampleParsesAndMapsTheDilipData) {
  const CalibrationSpec s = parse_calibration(design_example(), "/work/designs/calib.toml");
  EXPECT_EQ(s.name, "dilip2017-absorptivity");
  EXPECT_EQ(s.scene, std::filesystem::path("/work/designs/single-track-bed.toml"));
  EXPECT_EQ(s.mode, Mode::Direct);
  EXPECT_EQ(s.algorithm, Algorithm::Bobyqa);
  ASSERT_EQ(s.parameters.size(), 1u);
  EXPECT_EQ(s.parameters[0].line, 7);
  const CalibrationProblem p = build_problem(s, MeasuredTable::read_csv(s.data));
  ASSERT_EQ(p.rows.size(), 8u);
  ASSERT_EQ(p.observations.size(), 8u);
  // Row 1 of the file: 50 W, 500 mm/s, width 68 +- 10 um.
  EXPECT_EQ(p.rows[0].settings[0], (std::pair<std::string, double>{"laser.power_W", 50.0}));
  EXPECT_EQ(p.rows[0].settings[1].first, "laser.speed_m_per_s");
  EXPECT_DOUBLE_EQ(p.rows[0].settings[1].second, 0.5);
  EXPECT_DOUBLE_EQ(p.observations[0].measured, 68e-6);
  EXPECT_DOUBLE_EQ(p.observations[0].sd, 10e-6);
  EXPECT_DOUBLE_EQ(p.observations[7].measured, 130e-6);  // 195 W, 1000 mm/s
}

TEST(CalibrationFile, UnknownKeysNameTheLineAndTheClosestKey) {
  expect_rejected(replace(design_example(), "algorithm = ", "algoritm = "),
                  {"/tmp/calib.toml:6", "unknown key 'calibration.algoritm'", "did you mean 'algorithm'"});
  expect_rejected(replace(design_example(), "start = 0.30", "strat = 0.30"),
                  {"/tmp/calib.toml:9", "calibration.parameter.strat", "did you mean 'start'"});
  expect_rejected(replace(design_example(), "key = \"material.absorptivity\"", "key = \"material.absorbtivity\""),
                  {"/tmp/calib.toml:7", "not a scene key", "did you mean 'material.absorptivity'"});
  expect_rejected(replace(design_example(), "algorithm = \"bobyqa\"", "algorithm = \"lbfgs\""),
                  {"/tmp/calib.toml:6", "lbfgs", "bobyqa, cobyla, sbplx, direct or crs2"});
  expect_rejected(replace(design_example(), "quantity = \"melt_pool.width_m\"", "quantity = \"meltpool.width_m\""),
                  {"not a summary.json quantity", "did you mean 'melt_pool'"});
}

TEST(CalibrationFile, BoundsMustContainTheStartAndStayInTheKeysRange) {
  expect_rejected(replace(design_example(), "start = 0.30", "start = 0.95"),
                  {"/tmp/calib.toml:10", "bounds [0.1, 0.9] do not contain start = 0.95"});
  expect_rejected(replace(design_example(), "bounds = [0.1, 0.9]", "bounds = [0.9, 0.1]"), {"need lower < upper"});
  expect_rejected(replace(design_example(), "bounds = [0.1, 0.9]", "bounds = [0.1, 1.5]"),
                  {"leave the key's allowed range", "absorptivity"});
}

TEST(CalibrationFile, DataColumnsMustExist) {
  expect_rejected(replace(design_example(), "column = \"scan_speed_mm_s\"", "column = \"scan_speed_mms\""),
                  {"/tmp/calib.toml:14", "has no column 'scan_speed_mms'", "did you mean 'scan_speed_mm_s'"});
  expect_rejected(replace(design_example(), "sd_column = \"read_uncertainty_um\"", "sd_column = \"uncertainty_um\""),
                  {"/tmp/calib.toml:18", "has no column 'uncertainty_um'"});
}

TEST(CalibrationFile, UnitMismatchesAreCaughtBeforeAnySolverRuns) {
  // Speed column in mm/s mapped onto m/s without the 1e-3 factor.
  expect_rejected(replace(design_example(), "scale = 1e-3\n", ""),
                  {"/tmp/calib.toml:14", "unit mismatch", "'scan_speed_mm_s' is in mm_s", "scale must be 0.001, got 1"});
  // Width in um compared with a depth in m: fine dimensionally, wrong scale.
  expect_rejected(replace(design_example(), "scale = 1e-6", "scale = 1e-3"), {"scale must be 1e-06, got 0.001"});
  // A power column driving a length key.
  expect_rejected(replace(design_example(), "key = \"laser.power_W\"", "key = \"laser.spot_diameter_m\""),
                  {"unit mismatch", "'power_W' is a power", "is a length"});
}

TEST(CalibrationFile, TargetNeedsExactlyOneUncertainty) {
  expect_rejected(replace(design_example(), "sd_column = \"read_uncertainty_um\"\n", ""), {"exactly one of sd_column"});
  expect_rejected(replace(design_example(), "sd_column = \"read_uncertainty_um\"\n", "sd_column = \"read_uncertainty_um\"\nsd = 1e-5\n"),
                  {"exactly one of sd_column"});
  const CalibrationSpec s =
      parse_calibration(replace(design_example(), "sd_column = \"read_uncertainty_um\"\n", "sd = 12e-6\n"), "/tmp/c.toml");
  EXPECT_DOUBLE_EQ(build_problem(s, MeasuredTable::read_csv(s.data)).observations[3].sd, 12e-6);
}

class BadDataFile : public ::testing::Test {
 protected:
  std::filesystem::path csv = lpbf::test::scratch_path("bad_measured.csv");
  void write(const std::string& text) { std::ofstream(csv) << text; }
  std::string calib() { return replace(design_example(), kDilip.string(), csv.string()); }
  void TearDown() override { std::filesystem::remove(csv); }
};

TEST_F(BadDataFile, NonNumericCellNamesTheRowAndColumn) {
  write("power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n100,500,118,10\n150,fast,145,10\n");
  expect_rejected(calib(), {csv.string() + ":3", "column 'scan_speed_mm_s'", "'fast' is not a finite number"});
}

TEST_F(BadDataFile, MissingColumnAndRaggedRowAreRejected) {
  write("power_W,melt_pool_width_um,read_uncertainty_um\n100,118,10\n");
  expect_rejected(calib(), {"has no column 'scan_speed_mm_s'", "its columns are: power_W, melt_pool_width_um"});
  write("power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n100,500,118\n");
  expect_rejected(calib(), {csv.string() + ":2", "row has 3 fields, the header has 4"});
}

TEST_F(BadDataFile, EmptyInputCellOfAMeasuredRowAndBadSd) {
  write("power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n,500,118,10\n");
  expect_rejected(calib(), {csv.string() + ":2", "column 'power_W'", "empty input cell"});
  write("power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n100,500,118,0\n");
  expect_rejected(calib(), {csv.string() + ":2", "read_uncertainty_um", "must be > 0"});
  write("power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n-100,500,118,10\n");
  expect_rejected(calib(), {csv.string() + ":2", "outside the range of laser.power_W"});
}

TEST_F(BadDataFile, RowsWithoutMeasurementsAreSkippedAndQuotedFieldsRead) {
  write("# comment line\npower_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um,note\n"
        "100,500,118,10,\"as built, polished\"\n150,1000,,,\"not measured\"\n\n");
  const CalibrationSpec s = parse_calibration(calib(), "/tmp/c.toml");
  const MeasuredTable t = MeasuredTable::read_csv(s.data);
  EXPECT_EQ(t.text(0, 4), "as built, polished");
  const CalibrationProblem p = build_problem(s, t);
  EXPECT_EQ(p.rows.size(), 1u);
  EXPECT_EQ(p.rows[0].line, 3);
}

TEST(Units, SuffixesAndConversions) {
  EXPECT_EQ(unit_of_name("laser.speed_m_per_s")->dimension, "speed");
  EXPECT_EQ(unit_of_name("scan_speed_mm_s")->to_si, 1e-3);
  EXPECT_EQ(unit_of_name("melt_pool_width_um")->symbol, "um");
  EXPECT_EQ(unit_of_name("cooling_rate_K_per_s.median"), std::nullopt);
  EXPECT_EQ(unit_of_name("material.absorptivity"), std::nullopt);
  EXPECT_NO_THROW(check_scale("VED_J_mm3", "x_J_per_m3", 1e9, "t"));
  EXPECT_NO_THROW(check_scale("mode_label", "laser.power_W", 7.0, "t"));  // no unit: not checked
  EXPECT_THROW(check_scale("power_kW", "laser.power_W", 1.0, "t"), Error);
}


TEST(CalibrationFile, ShippedDilipDesignParsesAndItsCasesAreValidScenes) {
  const auto file = std::filesystem::path(LPBF_SOURCE_DIR) / "designs/calibration-dilip2017.toml";
  const CalibrationSpec s = load_calibration(file);
  EXPECT_EQ(s.mode, Mode::Surrogate);
  ASSERT_EQ(s.parameters.size(), 2u);
  const CalibrationProblem p = build_problem(s, MeasuredTable::read_csv(s.data));
  EXPECT_EQ(p.observations.size(), 8u);
  const nlohmann::json base = io::load_scene(s.scene, s.set);
  for (const auto& row : p.rows) {
    nlohmann::json scene = base;
    for (const auto& [k, v] : row.settings) io::set_scene_value(scene, k, v, "test");
    for (const auto& q : s.parameters)
      for (const double v : {q.lower, q.start, q.upper}) {
        io::set_scene_value(scene, q.key, v, "test");
        EXPECT_NO_THROW(io::validate_scene(scene)) << q.key << " = " << v;
      }
  }
}

}  // namespace
}  // namespace lpbf::calibrate

namespace lpbf::calibrate {
namespace {

const std::filesystem::path kCunningham =
    std::filesystem::path(LPBF_SHARED_DATA_DIR) / "ti64_keyhole_depth_cunningham2019_spot140.csv";

// Calibrate on one scan speed of Cunningham et al.'s keyhole depths, keep the others to predict.
std::string cunningham(const std::string& filter) {
  return "[calibration]\nname = \"cunningham-400\"\nscene = \"s.toml\"\ndata = \"" + kCunningham.string() +
         "\"\n[[calibration.parameter]]\nkey = \"material.absorptivity\"\nstart = 0.35\nbounds = [0.1, 0.9]\n"
         "[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
         "[[calibration.input]]\ncolumn = \"scan_speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
         "[[calibration.target]]\ncolumn = \"vapor_depression_depth_um\"\nquantity = \"melt_pool.keyhole_depth_m\"\n"
         "scale = 1e-6\nsd_column = \"read_uncertainty_um\"\n" +
         filter;
}

TEST(CalibrationFile, FiltersSelectTheRowsTheFitUsesAndKeepTheRestOut) {
  const auto s = parse_calibration(cunningham("[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nequals = 400\n"),
                                   "/tmp/c.toml");
  const auto table = MeasuredTable::read_csv(s.data);
  const auto p = build_problem(s, table);
  ASSERT_EQ(p.rows.size(), 8u);   // Fig. 3C at 400 mm/s: 125-260 W
  for (const auto& row : p.rows) EXPECT_DOUBLE_EQ(row.settings[1].second, 0.4);
  EXPECT_EQ(p.filtered_out.size(), table.rows() - 8);
  EXPECT_EQ(build_problem(parse_calibration(cunningham(""), "/tmp/c.toml"), table).rows.size(), table.rows());
  // Two filters must both hold: 700 mm/s rows from 200 W up.
  const auto both = parse_calibration(cunningham("[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nrange = [700, 700]\n"
                                                 "[[calibration.filter]]\ncolumn = \"power_W\"\nrange = [200, 1000]\n"),
                                      "/tmp/c.toml");
  EXPECT_EQ(build_problem(both, table).rows.size(), 8u);   // 210-520 W at 700 mm/s
  // The rows held out for prediction are the complement: 160 W at 700 mm/s and the 400 and
  // 1000 mm/s series; without filters none.
  const auto held = build_problem(both, table, RowSet::LeftOut);
  EXPECT_EQ(held.rows.size(), table.rows() - 8);
  EXPECT_EQ(held.filtered_out.size(), 8u);
  for (const auto& row : held.rows)
    EXPECT_TRUE(row.settings[1].second != 0.7 || row.settings[0].second < 200.0) << "line " << row.line;
  EXPECT_TRUE(build_problem(parse_calibration(cunningham(""), "/tmp/c.toml"), table, RowSet::LeftOut).observations.empty());
}

TEST(CalibrationFile, BadFiltersNameTheLineAndWhatWasExpected) {
  expect_rejected(cunningham("[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\n"),
                  {"/tmp/calib.toml:", "exactly one of equals = value or range = [lo, hi]"});
  expect_rejected(cunningham("[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nrange = [1000, 400]\n"),
                  {"range must be [lo, hi]"});
  expect_rejected(cunningham("[[calibration.filter]]\ncolumn = \"speed\"\nequals = 400\n"), {"has no column 'speed'"});
  expect_rejected(cunningham("[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nequals = 550\n"),
                  {"the [[calibration.filter]] entries leave none of the"});
  expect_rejected(cunningham("[[calibration.filter]]\ncolumn = \"scan_speed_mm_s\"\nequal = 400\n"),
                  {"unknown key 'calibration.filter.equal'", "did you mean 'equals'"});
}

}  // namespace
}  // namespace lpbf::calibrate
