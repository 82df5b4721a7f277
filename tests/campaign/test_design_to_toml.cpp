// Design::to_toml() is the provenance text of a design built in memory: read back, it must be
// the same design (same points, same text again), and a list design built in code must expand
// to the points its levels zip.
#include <gtest/gtest.h>

#include "campaign/design.hpp"
#include "campaign/sampling.hpp"
#include "campaign/study.hpp"
#include "solver/base/error.hpp"
#include "tests/campaign/helpers.hpp"

namespace lpbf::campaign::test {
namespace {

using nlohmann::json;

void expect_same_design(const Design& d) {
  const Design again = parse_design(d.to_toml(), d.file);
  EXPECT_EQ(again.to_toml(), d.to_toml());
  EXPECT_EQ(again.name, d.name);
  EXPECT_EQ(again.base_scene, d.base_scene);
  EXPECT_EQ(again.exec.retries, d.exec.retries);
  EXPECT_EQ(again.exec.policy, d.exec.policy);
  EXPECT_EQ(again.exec.timeout_s, d.exec.timeout_s);
  EXPECT_EQ(sample_points(again), sample_points(d));
}

TEST(DesignToToml, TheQuickstartDesignReadsBackAsTheSameDesign) {
  const Design d = load_design(fs::path(LPBF_SOURCE_DIR) / "designs/quickstart.toml");
  ASSERT_FALSE(sample_points(d).empty());
  expect_same_design(d);
}

TEST(DesignToToml, RangesScalesConstraintsAndSamplersSurviveTheRoundTrip) {
  const auto dir = scratch("to-toml");
  write_scene(dir);
  const std::string text =
      "[campaign]\nname = \"rt \\\"quoted\\\"\"\ndescription = \"a\\nb\"\nscene = \"scene.toml\"\nset = [\"laser.spot_diameter_m=80e-6\"]\n"
      "[[factor]]\nkey = \"laser.power_W\"\nrange = [50, 400]\nscale = \"log\"\n"
      "[[factor]]\nkey = \"laser.speed_m_per_s\"\nrange = [0.2, 1.5]\n"
      "[sampling]\nmethod = \"sobol\"\nsamples = 7\nseed = 11\nscramble = true\nmax_points = 500\n"
      "[[constraint]]\nname = \"energy\"\nexpr = \"laser.power_W / laser.speed_m_per_s\"\nmin = 100\nmax = 1500.5\n"
      "[execution]\njobs = 3\ntimeout_s = 12.25\nretries = 2\nsolver = [\"/bin/true\", \"-x\"]\nthreads_per_case = 2\n";
  write(dir / "rt.toml", text);
  const Design d = load_design(dir / "rt.toml");
  expect_same_design(d);
  const Design again = parse_design(d.to_toml(), d.file);
  EXPECT_EQ(again.description, "a\nb");
  EXPECT_EQ(again.constraints.at(0).max, 1500.5);
  EXPECT_EQ(again.exec.solver, d.exec.solver);
  EXPECT_TRUE(again.factors.at(0).log_scale);
}

TEST(DesignToToml, AListDesignBuiltInCodeZipsItsLevelsAndChecksThemAgainstTheSchema) {
  const auto dir = scratch("list-design");
  write_scene(dir);
  DesignHead head{dir / "virtual.toml", "built", "in code", dir / "scene.toml", {}};
  Execution exec;
  exec.retries = 3;  // without on_failure = "retry" a design file drops them too
  const Design d = list_design(head, {{"laser.power_W", {100.0, 200.0}}, {"physics.enable", {json::array({"analytic"}), json::array({"conduction"})}}}, exec);
  EXPECT_EQ(d.exec.retries, 0);
  EXPECT_FALSE(fs::exists(dir / "virtual.toml"));
  const auto points = sample_points(d);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1]["laser.power_W"], 200.0);
  EXPECT_EQ(points[1]["physics.enable"], json::array({"conduction"}));
  expect_same_design(d);
  EXPECT_THROW(list_design(head, {{"laser.power_W", {-5.0}}}, exec), Error);
  EXPECT_THROW(list_design(head, {{"laser.powr_W", {5.0}}}, exec), Error);
  EXPECT_THROW(list_design(head, {{"laser.power_W", {1.0, 2.0}}, {"laser.speed_m_per_s", {1.0}}}, exec), Error);
}

TEST(DesignToToml, TheStudyDesignListsRungZeroOnceThenEverySpacingPerRung) {
  const auto dir = scratch("study-design");
  write_scene(dir);
  StudyRequest req;
  req.scene_file = dir / "scene.toml";
  req.db = (dir / "s.db").string();
  req.rungs = {0, 1};
  req.spacings_m = {10e-6, 5e-6};
  validate(req);
  const Design d = study_design(req);
  EXPECT_EQ(d.name, study_campaign_name(req));
  EXPECT_EQ(d.file.parent_path(), fs::absolute(dir / "s.db.cases" / "study"));
  const auto points = sample_points(d);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0]["physics.enable"], json::array({"analytic"}));
  EXPECT_EQ(points[0]["numerics.spacing_m"], 5e-6);
  EXPECT_EQ(points[1]["numerics.spacing_m"], 10e-6);
  EXPECT_EQ(points[2]["numerics.spacing_m"], 5e-6);
  EXPECT_FALSE(fs::exists(dir / "s.db.cases"));
  expect_same_design(d);
}

}  // namespace
}  // namespace lpbf::campaign::test
