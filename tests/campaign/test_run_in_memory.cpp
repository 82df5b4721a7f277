// The manager's retry, abort and resume rules, driven in memory: a design built from text, an
// in-memory store and an executor whose jobs finish as a script says, without any process.
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "campaign/design.hpp"
#include "campaign/manager.hpp"
#include "campaign/store/campaign_store.hpp"
#include "campaign/store/database.hpp"
#include "solver/base/error.hpp"
#include "tests/campaign/helpers.hpp"

namespace lpbf::campaign::test {
namespace {

// Every submitted job starts at once and finishes at the next wait with the status the script
// gives for (point power, attempt of that case within this executor).
class ScriptedExecutor : public Executor {
 public:
  using Script = std::function<AttemptStatus(double power_W, int attempt)>;
  ScriptedExecutor(int slots, Script script) : slots_(slots), script_(std::move(script)) {}

  int slots() const override { return slots_; }
  int busy() const override { return static_cast<int>(running_.size()); }
  void submit(const Job& job) override {
    running_.push_back(job);
    submitted.push_back(job.id);
  }
  void wait_events(double, std::vector<Started>& started, std::vector<Outcome>& finished) override {
    for (const auto& j : running_) {
      started.push_back({j.id, j.attempt_id, 0, 0, "fake-host", 1});
      Outcome o;
      o.id = j.id;
      o.attempt_id = j.attempt_id;
      o.status = script_(power_of(j), ++tries_[j.id]);
      o.reason = has_result(o.status) ? "" : "scripted";
      o.host = "fake-host";
      o.worker = 1;
      if (has_result(o.status)) o.summary_text = R"({"status": "ok", "melt_pool": {"depth_m": 2e-05}})";
      finished.push_back(std::move(o));
    }
    running_.clear();
  }
  void cancel_all() override {}

  std::vector<std::string> submitted;  // case ids, in submission order

 private:
  // The manager writes the case's scene next to its job; the power is read back from it.
  static double power_of(const Job& j) {
    const auto text = read(fs::path(j.workdir) / "scene.toml");
    const auto at = text.find("power_W = ");
    return std::stod(text.substr(at + 10));
  }

  int slots_;
  Script script_;
  std::vector<Job> running_;
  std::map<std::string, int> tries_;
};

struct InMemoryRun : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = scratch(std::string("mem-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    write_scene(dir);
  }
  Design design_with(const std::string& execution) {
    return parse_design(design("mem", "[100.0, 150.0, 200.0, 250.0]", "[0.5]", execution), dir / "mem.toml");
  }
  RunOptions options() {
    RunOptions o;
    o.solver.command = {"fake-solver"};
    o.solver.identity = "fake-solver 1.0";
    o.solver.binary_sha256 = std::string(64, '0');
    o.work_dir = dir / "work";
    o.quiet = true;
    return o;
  }
};

// Status text of each attempt of every case, in point order.
std::vector<std::vector<std::string>> attempt_statuses(CampaignStore& store) {
  auto rd = store.reader();
  std::vector<std::vector<std::string>> out;
  for (const auto& c : rd.study_cases("mem")) {
    std::vector<std::string> s;
    for (const auto& a : rd.attempts(c.case_id)) s.push_back(a.status);
    out.push_back(s);
  }
  return out;
}

TEST_F(InMemoryRun, AFailingCaseIsRetriedAfterTheOthersUntilItsBudgetIsUsed) {
  const Design d = design_with("retries = 2\non_failure = \"retry\"\n");
  CampaignStore store(kInMemory);
  // 150 W fails twice, then succeeds; 250 W always fails.
  ScriptedExecutor ex(1, [](double p, int attempt) {
    if (p == 150.0 && attempt <= 2) return AttemptStatus::Failed;
    return p == 250.0 ? AttemptStatus::Crashed : AttemptStatus::Ok;
  });
  EXPECT_EQ(run_campaign(d, {}, options(), store, ex), 1);
  const auto statuses = attempt_statuses(store);
  ASSERT_EQ(statuses.size(), 4u);
  EXPECT_EQ(statuses[0], (std::vector<std::string>{"ok"}));
  EXPECT_EQ(statuses[1], (std::vector<std::string>{"failed", "failed", "ok"}));
  EXPECT_EQ(statuses[2], (std::vector<std::string>{"ok"}));
  EXPECT_EQ(statuses[3], (std::vector<std::string>{"crashed", "crashed", "crashed"}));  // 1 + retries
  // A retry waits behind the cases not yet tried: 150 W's second attempt comes after 250 W's first.
  ASSERT_EQ(ex.submitted.size(), 1u + 3u + 1u + 3u);
  EXPECT_EQ(ex.submitted[1], ex.submitted[4]);
  EXPECT_NE(ex.submitted[2], ex.submitted[1]);
  auto rd = store.reader();
  const auto id = rd.campaign_id("mem");
  ASSERT_TRUE(id);
  const auto failures = rd.failures(*id);
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].status, "crashed");
  EXPECT_EQ(failures[0].attempt_no, 3);
  EXPECT_EQ(failures[0].values["laser.power_W"], 250.0);
}

TEST_F(InMemoryRun, AbortStopsAtTheFirstCaseWithoutAttemptsLeft) {
  const Design d = design_with("retries = 0\non_failure = \"abort\"\n");
  CampaignStore store(kInMemory);
  ScriptedExecutor ex(1, [](double p, int) { return p == 150.0 ? AttemptStatus::Timeout : AttemptStatus::Ok; });
  EXPECT_EQ(run_campaign(d, {}, options(), store, ex), 1);
  // 100 W ran, 150 W failed, nothing after it was started.
  EXPECT_EQ(ex.submitted.size(), 2u);
  const auto statuses = attempt_statuses(store);
  EXPECT_EQ(statuses[2].size(), 0u);
  EXPECT_EQ(statuses[3].size(), 0u);
  auto rd = store.reader();
  const auto run = rd.latest_run(*rd.campaign_id("mem"));
  ASSERT_TRUE(run);
  EXPECT_EQ(run->outcome, "aborted");
}

TEST_F(InMemoryRun, ARerunResumesOnlyWhatIsUnfinishedAndRetryFailedGivesFailuresAnotherRound) {
  const Design d = design_with("retries = 0\non_failure = \"continue\"\n");
  CampaignStore store(kInMemory);
  {
    ScriptedExecutor ex(2, [](double p, int) { return p == 200.0 ? AttemptStatus::Nonfinite : AttemptStatus::Ok; });
    EXPECT_EQ(run_campaign(d, {}, options(), store, ex), 1);
    EXPECT_EQ(ex.submitted.size(), 4u);
  }
  {
    // The same design again: nothing is registered twice and the exhausted failure is not rerun.
    ScriptedExecutor ex(2, [](double, int) { return AttemptStatus::Ok; });
    EXPECT_EQ(run_campaign(d, {}, options(), store, ex), 1);
    EXPECT_TRUE(ex.submitted.empty());
  }
  {
    ScriptedExecutor ex(2, [](double, int) { return AttemptStatus::Ok; });
    RunOptions o = options();
    o.retry_failed = true;
    EXPECT_EQ(run_campaign(d, {}, o, store, ex), 0);
    ASSERT_EQ(ex.submitted.size(), 1u);
  }
  const auto statuses = attempt_statuses(store);
  EXPECT_EQ(statuses[2], (std::vector<std::string>{"nonfinite", "ok"}));
  auto rd = store.reader();
  const auto id = *rd.campaign_id("mem");
  EXPECT_EQ(rd.point_counts(id).points, 4);  // one batch, registered once
  EXPECT_TRUE(rd.failures(id).empty());
  EXPECT_EQ(rd.ok_cases(id).size(), 4u);
}

TEST_F(InMemoryRun, AChangedDesignUnderTheSameNameIsRefusedWithNothingWritten) {
  CampaignStore store(kInMemory);
  ScriptedExecutor ex(1, [](double, int) { return AttemptStatus::Ok; });
  EXPECT_EQ(run_campaign(design_with(""), {}, options(), store, ex), 0);
  const Design changed = parse_design(design("mem", "[100.0, 300.0]", "[0.5]"), dir / "mem.toml");
  try {
    run_campaign(changed, {}, options(), store, ex);
    FAIL() << "a changed design was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exists with a different design"), std::string::npos) << e.what();
  }
  auto rd = store.reader();
  EXPECT_EQ(rd.point_counts(*rd.campaign_id("mem")).points, 4);
  EXPECT_EQ(ex.submitted.size(), 4u);
}

}  // namespace
}  // namespace lpbf::campaign::test
