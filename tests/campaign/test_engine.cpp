// End to end through `lpbf campaign run` with the fake solver: failures are recorded and the
// rest completes, retries, timeouts, the failure policy, beds, extend, shared cases, queries.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "campaign/store/database.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign::test;

TEST(Engine, CrashHangNanDivergenceAreRecordedAndTheRestCompletes) {
  const auto dir = scratch("failures");
  write_scene(dir);
  write(dir / "d.toml", design("mixed", "[100.0, 150.0, 555, 666, 777, 888, 999]", "[0.5, 1.0]", "jobs = 2\ntimeout_s = 1.0\nretries = 1\n"));
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "f.db"}, dir);
  EXPECT_EQ(r.code, 1) << r.err;  // failures present
  const auto db = dir / "f.db";
  EXPECT_EQ(count(db, "SELECT count(*) FROM results"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM result WHERE status = 'diverged'"), 2);
  // Retried once (retries = 1): two attempts each for the transient classes, one for divergence.
  for (const auto& [power, status, attempts] : {std::tuple{555, "failed", 2}, std::tuple{666, "crashed", 2},
                                                 std::tuple{777, "timeout", 2}, std::tuple{888, "nonfinite", 2},
                                                 std::tuple{999, "diverged", 1}}) {
    const auto where = " FROM attempt a JOIN case_ c USING (case_id) WHERE c.power_W = " + std::to_string(power);
    EXPECT_EQ(count(db, "SELECT count(*)" + where), 2 * attempts) << power;
    EXPECT_EQ(count(db, "SELECT count(*)" + where + " AND a.status = '" + status + "'"), 2 * attempts) << power;
  }
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt a JOIN case_ c USING (case_id) WHERE c.power_W = 666 AND term_signal = 11"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt a JOIN case_ c USING (case_id) WHERE c.power_W = 555 AND exit_code = 1 "
                      "AND stderr_tail LIKE '%requested failure%'"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt WHERE status = 'timeout' AND wall_s < 10"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt WHERE status = 'running'"), 0);
  // Provenance on every attempt.
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt WHERE solver_version = 'fake-solver 1.0' AND length(solver_binary_sha256) = 64 "
                      "AND length(scene_sha256) = 64 AND host <> '' AND threads >= 1 AND finished_utc IS NOT NULL"),
            count(db, "SELECT count(*) FROM attempt"));
  // Status names each failure with its reason.
  const auto st = run_lpbf({"campaign", "status", "--db", "f.db"}, dir);
  EXPECT_EQ(st.code, 0) << st.err;
  for (const char* s : {"SIGSEGV", "wall-clock limit", "NaN", "time step collapsed", "exited with code 1"})
    EXPECT_NE(st.out.find(s), std::string::npos) << s << "\n" << st.out;
  // A second run does not retry exhausted failures (nothing reruns silently)...
  const auto again = run_lpbf({"campaign", "run", "d.toml", "--db", "f.db"}, dir);
  EXPECT_EQ(again.code, 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt"), 22);
}

TEST(Engine, RetryFailedGivesExhaustedCasesAnotherRound) {
  const auto dir = scratch("retry");
  write_scene(dir);
  write(dir / "d.toml", design("r", "[555, 100.0]", "[0.5]"));
  EXPECT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "r.db"}, dir).code, 1);
  EXPECT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "r.db"}, dir).code, 1);
  EXPECT_EQ(count(dir / "r.db", "SELECT count(*) FROM attempt"), 2);
  EXPECT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "r.db", "--retry-failed"}, dir).code, 1);
  EXPECT_EQ(count(dir / "r.db", "SELECT count(*) FROM attempt"), 3);
  EXPECT_EQ(count(dir / "r.db", "SELECT max(attempt_no) FROM attempt"), 2);
}

TEST(Engine, AbortPolicyStopsHandingOutCases) {
  const auto dir = scratch("abort");
  write_scene(dir);
  write(dir / "d.toml", design("abort", "[666, 100.0, 110.0, 120.0, 130.0, 140.0]", "[0.5]", "jobs = 1\non_failure = \"abort\"\n"));
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "a.db"}, dir);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(count(dir / "a.db", "SELECT count(*) FROM attempt"), 1);
  EXPECT_NE(r.err.find("abort"), std::string::npos) << r.err;
}

TEST(Engine, DryRunStoresNothing) {
  const auto dir = scratch("dry");
  write_scene(dir);
  write(dir / "d.toml", design("dry", "[100.0, 150.0]", "[0.5, 1.0]"));
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "dry.db", "--dry-run"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("4 to run"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "dry.db"));
}

TEST(Engine, CasesAreSharedBetweenCampaignsAndNeverRunTwice) {
  const auto dir = scratch("shared");
  write_scene(dir);
  write(dir / "a.toml", design("first", "[100.0, 150.0]", "[0.5, 1.0]"));
  write(dir / "b.toml", design("second", "[150.0, 200.0]", "[0.5, 1.0]"));
  const std::vector<std::pair<std::string, std::string>> env = {{"FAKE_SOLVER_LOG", (dir / "log").string()}};
  ASSERT_EQ(run_lpbf({"campaign", "run", "a.toml", "--db", "s.db"}, dir, env).code, 0);
  ASSERT_EQ(run_lpbf({"campaign", "run", "b.toml", "--db", "s.db"}, dir, env).code, 0);
  ASSERT_EQ(run_lpbf({"campaign", "run", "a.toml", "--db", "s.db"}, dir, env).code, 0);  // resume: nothing left
  const auto db = dir / "s.db";
  EXPECT_EQ(count(db, "SELECT count(*) FROM case_"), 6);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt"), 6);
  EXPECT_EQ(count(db, "SELECT count(*) FROM campaign_results"), 8);
  const auto log = read(dir / "log");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 12);  // 6 starts + 6 dones
}

TEST(Engine, ExtendAddsOnlyNewPoints) {
  const auto dir = scratch("extend");
  write_scene(dir);
  write(dir / "d.toml", design("ext", "[100.0, 150.0]", "[0.5]"));
  ASSERT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "e.db"}, dir).code, 0);
  // Running an edited design under the same name is refused (nothing stored changes) ...
  write(dir / "d.toml", design("ext", "[100.0, 150.0, 200.0]", "[0.5]"));
  const auto refused = run_lpbf({"campaign", "run", "d.toml", "--db", "e.db"}, dir);
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.err.find("campaign extend"), std::string::npos) << refused.err;
  // ... extend adds the new level, and a CSV adds more.
  const auto e = run_lpbf({"campaign", "extend", "d.toml", "--db", "e.db"}, dir);
  EXPECT_EQ(e.code, 0) << e.err;
  write(dir / "more.csv", "laser.power_W,laser.speed_m_per_s\n175,0.7\n");
  EXPECT_EQ(run_lpbf({"campaign", "extend", "d.toml", "--db", "e.db", "--points", "more.csv"}, dir).code, 0);
  const auto db = dir / "e.db";
  EXPECT_EQ(count(db, "SELECT count(*) FROM point"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt"), 4);
  EXPECT_EQ(count(db, "SELECT max(batch) FROM design"), 2);
}

TEST(Engine, LhsExtendDrawsANewBatch) {
  const auto dir = scratch("lhsext");
  write_scene(dir);
  write(dir / "d.toml", "[campaign]\nname = \"l\"\nscene = \"scene.toml\"\n[[factor]]\nkey = \"laser.power_W\"\nrange = [100.0, 200.0]\n"
                        "[sampling]\nmethod = \"lhs\"\nsamples = 4\nseed = 3\n[execution]\nsolver = [\"" + fake_solver() + "\"]\n");
  ASSERT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "l.db"}, dir).code, 0);
  EXPECT_EQ(run_lpbf({"campaign", "extend", "d.toml", "--db", "l.db"}, dir).code, 2);  // needs --samples
  ASSERT_EQ(run_lpbf({"campaign", "extend", "d.toml", "--db", "l.db", "--samples", "3"}, dir).code, 0);
  EXPECT_EQ(count(dir / "l.db", "SELECT count(DISTINCT case_id) FROM point"), 7);
  EXPECT_EQ(count(dir / "l.db", "SELECT count(*) FROM results"), 7);
}

TEST(Engine, OneBedIsBuiltAndServesEveryLaserSetting) {
  const auto dir = scratch("bed");
  write_scene(dir, "[powder]\nseed = 3\nlayer_thickness_m = 50e-6\n");
  write(dir / "d.toml", design("bed", "[100.0, 150.0]", "[0.5, 1.0]", "jobs = 2\n"));
  const std::vector<std::pair<std::string, std::string>> env = {{"FAKE_SOLVER_LOG", (dir / "log").string()}};
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "b.db"}, dir, env);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto log = read(dir / "log");
  EXPECT_EQ(log.find("bed bed"), log.rfind("bed bed")) << log;  // exactly one bed run
  const auto db = dir / "b.db";
  EXPECT_EQ(count(db, "SELECT count(*) FROM bed WHERE status = 'ok' AND length(sha256) = 64"), 1);
  EXPECT_EQ(count(db, "SELECT count(DISTINCT bed_id) FROM case_"), 1);
  // Every case ran on the cached bed file, while its id was computed on the designed scene.
  EXPECT_EQ(count(db, "SELECT count(*) FROM result r JOIN bed b ON r.summary_json ->> '$.provenance.bed_file' = b.path"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM case_ WHERE key_json ->> '$.scene.powder.method' = 'rain'"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM attempt WHERE solver_command_json LIKE '%powder.method=file%'"), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM bed WHERE stdout_json ->> '$.grains' = 12"), 1);
}

TEST(Engine, WindowQueryAndExportAnswerProcessWindowQuestions) {
  const auto dir = scratch("window");
  write_scene(dir);
  write(dir / "d.toml", design("w", "[100.0, 150.0, 200.0]", "[0.4, 0.8, 1.2]", "jobs = 2\n"));
  ASSERT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "w.db"}, dir).code, 0);
  // Fake solver: depth = 2e-7 P / sqrt(v).  At 150 W, > 30 um for v < 1 m/s.
  const auto sql = run_lpbf({"query", "--db", "w.db", "--format", "csv",
                         "SELECT speed_m_per_s FROM results WHERE power_W = 150 AND melt_depth_m > 30e-6 ORDER BY speed_m_per_s"}, dir);
  EXPECT_EQ(sql.code, 0) << sql.err;
  EXPECT_EQ(sql.out, "speed_m_per_s\n0.4\n0.8\n");
  const auto win = run_lpbf({"query", "--db", "w.db", "--format", "csv", "--window", "melt_depth_m > 30e-6 and laser.power_W < 175"}, dir);
  EXPECT_EQ(win.code, 0) << win.err;
  EXPECT_EQ(win.out.substr(0, win.out.find('\n')), "power_W,speed_m_per_s,melt_depth_m,regime");
  EXPECT_EQ(std::count(win.out.begin(), win.out.end(), '\n'), 1 + 3);  // 100/0.4, 150/0.4, 150/0.8
  const auto bad = run_lpbf({"query", "--db", "w.db", "--window", "melt_dept_m > 1; DROP TABLE result"}, dir);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("melt_depth_m"), std::string::npos) << bad.err;
  const auto js = run_lpbf({"export", "--db", "w.db", "--format", "json"}, dir);
  EXPECT_EQ(js.code, 0);
  EXPECT_EQ(nlohmann::json::parse(js.out).size(), 9u);
  const auto csv = run_lpbf({"export", "--db", "w.db", "--format", "csv", "--campaign", "w"}, dir);
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 10);
  // Writes are refused on the read-only connection.
  EXPECT_EQ(run_lpbf({"query", "--db", "w.db", "DELETE FROM result"}, dir).code, 2);
  EXPECT_EQ(count(dir / "w.db", "SELECT count(*) FROM result"), 9);
}
