// `lpbf report` end to end on a database holding every section's data (report_fixture.hpp) and on
// one holding a bare campaign: every section present, the numbers it shows are the database's,
// absent data said in one line, and the page never written over the database.
#include <regex>

#include <gtest/gtest.h>

#include "campaign/report/sections.hpp"
#include "report_fixture.hpp"

namespace {

using namespace lpbf::report::test;

// The text of <section id="ID">...</section>.
std::string section_of(const std::string& page, const std::string& id) {
  const auto start = page.find("<section id=\"" + id + "\">");
  if (start == std::string::npos) return "";
  return page.substr(start, page.find("</section>", start) - start);
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(ReportPage, EverySectionShowsWhatTheDatabaseHolds) {
  const auto& f = full_db();
  const auto dir = scratch("report-page");
  const std::string page = report_page(f.db, dir);
  for (const char* id : lpbf::report::kSectionIds) EXPECT_FALSE(section_of(page, id).empty()) << id;
  // No network, no script: the page stands alone.
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_EQ(occurrences(page, "http://"), occurrences(page, "<svg xmlns=\"http://www.w3.org/2000/svg\"")) << "only the SVG namespace";
  EXPECT_EQ(occurrences(page, "https://"), 0u);

  const auto summary = section_of(page, "summary");
  const long ok = count(f.db, "SELECT count(DISTINCT p.case_id) FROM point p JOIN campaign k USING (campaign_id) JOIN result r "
                              "ON r.case_id = p.case_id WHERE k.name = 'window' AND r.status = 'ok'");
  EXPECT_EQ(ok, 9);
  EXPECT_NE(summary.find("12 case(s): 9 ok, 3 failed"), std::string::npos) << summary;
  EXPECT_NE(summary.find("laser.power_W, laser.speed_m_per_s"), std::string::npos);
  EXPECT_NE(summary.find("fake-solver 1.0"), std::string::npos) << "the solver identity";

  const auto window = section_of(page, "process-window");
  // 12 cases of 'window' as points (9 with a regime, 3 failed), the boundary between regimes,
  // two surrogate panels, and three measured points on the map and on each panel.
  const auto regimes = rows(f.db, "SELECT count(*) || ' ' || regime FROM campaign_results WHERE campaign = 'window' GROUP BY regime "
                                  "ORDER BY regime");
  ASSERT_EQ(regimes.size(), 2u) << "the fixture's map spans two regimes";
  EXPECT_NE(window.find("9 case(s) with a result: " + regimes[0] + ", " + regimes[1] + "."), std::string::npos) << window.substr(0, 400);
  EXPECT_NE(window.find("regime boundary (nearest case)"), std::string::npos);
  EXPECT_NE(window.find("failed (3)"), std::string::npos);
  EXPECT_NE(window.find("Surrogate model 1 (gp, melt_pool.depth_m)"), std::string::npos);
  EXPECT_NE(window.find("± sd"), std::string::npos);
  EXPECT_GE(occurrences(window, "measured (calibration data)"), 3u);
  EXPECT_NE(window.find("widths: "), std::string::npos) << "measured point tooltips name the calibration";

  const auto cv = section_of(page, "cross-validation");
  EXPECT_NE(cv.find("3-fold cross-validation"), std::string::npos) << cv.substr(0, 600);
  EXPECT_NE(cv.find("held-out mean ± sd"), std::string::npos);
  EXPECT_EQ(occurrences(cv, "class=\"error-bar\""), 9u) << "one bar per training case";

  const auto cal = section_of(page, "calibration");
  EXPECT_NE(cal.find("material.absorptivity"), std::string::npos);
  EXPECT_NE(cal.find("95 % interval"), std::string::npos);
  EXPECT_NE(cal.find("residuals of melt_pool_width_um"), std::string::npos);
  EXPECT_NE(cal.find("power_W = 120, scan_speed_mm_s = 800"), std::string::npos);

  const auto acc = section_of(page, "accuracy");
  EXPECT_NE(acc.find("Reference: rung 2 at p = 5 µm"), std::string::npos) << acc.substr(0, 600);
  EXPECT_NE(acc.find("melt_pool.depth_m: accuracy vs cost"), std::string::npos);
  EXPECT_NE(acc.find("rung 1"), std::string::npos);

  const auto fail = section_of(page, "failures");
  EXPECT_NE(fail.find("3 case(s) did not finish ok"), std::string::npos) << fail.substr(0, 600);
  EXPECT_NE(fail.find("cannot converge the start-up (requested failure)"), std::string::npos) << "stderr tail";
  EXPECT_NE(fail.find("<td>555</td>"), std::string::npos);
  EXPECT_NE(fail.find("<td>1</td>"), std::string::npos) << "exit code 1";

  const auto fields = section_of(page, "fields");
  EXPECT_NE(fields.find("fields.h5"), std::string::npos) << fields.substr(0, 600);
  EXPECT_NE(fields.find("scripts/plot_case.py"), std::string::npos);
}

TEST(ReportPage, OneCampaignOnlyAndAbsentSectionsSaySo) {
  const auto& f = full_db();
  const auto dir = scratch("report-one");
  const std::string page = report_page(f.db, dir, {"--campaign", "window"});
  const auto summary = section_of(page, "summary");
  EXPECT_EQ(occurrences(summary, "<h3>Campaign "), 1u) << "the study and the calibration's campaign are left out";
  EXPECT_NE(section_of(page, "accuracy").find("No accuracy study in this database"), std::string::npos);
  EXPECT_NE(section_of(page, "calibration").find("No calibration"), std::string::npos);
  EXPECT_NE(section_of(page, "cross-validation").find("3-fold"), std::string::npos) << "the surrogate of 'window' stays";

  // A bare campaign whose cases kept no fields: every section is still there, the empty ones in one line.
  const auto bare = finished_campaign("report-bare", "bare", "b.db", "[100.0, 150.0]", "[0.5, 1.0]");
  lpbf::campaign::Db((bare / "b.db").string(), lpbf::campaign::Db::Mode::ReadWrite).exec("DELETE FROM artifact WHERE kind <> 'summary.json'");
  const std::string p2 = report_page(bare / "b.db", bare);
  for (const char* id : lpbf::report::kSectionIds) EXPECT_FALSE(section_of(p2, id).empty()) << id;
  EXPECT_NE(section_of(p2, "process-window").find("One regime only"), std::string::npos);
  for (const char* id : {"cross-validation", "calibration", "accuracy", "failures", "fields"})
    EXPECT_EQ(occurrences(section_of(p2, id), "class=\"absent\""), 1u) << id;

  const auto r = run_lpbf({"report", "--db", "b.db", "--campaign", "nope", "--out", "x"}, bare);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no campaign 'nope' (it holds bare)"), std::string::npos) << r.err;
}

TEST(ReportPage, RefusesToWriteOverTheDatabase) {
  const auto dir = finished_campaign("report-guard", "g", "index.html", "[100.0]", "[0.5, 1.0]");
  const auto before = read(dir / "index.html");
  const auto r = run_lpbf({"report", "--db", "index.html", "--out", "."}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("refusing to overwrite"), std::string::npos) << r.err;
  EXPECT_EQ(read(dir / "index.html"), before);
  EXPECT_FALSE(fs::exists(dir / ".index.html.part"));
}

}  // namespace
