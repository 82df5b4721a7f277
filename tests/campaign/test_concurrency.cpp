// Readers never block the writer: status and query run while a campaign writes, and a reader
// holding a read transaction open does not stop the manager from committing.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "campaign/process.hpp"
#include "campaign/store.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using namespace lpbf::campaign::test;

TEST(Concurrency, StatusAndQueryWhileACampaignWrites) {
  const auto dir = scratch("concurrent");
  write_scene(dir);
  write(dir / "d.toml", design("c", "[100.0, 110.0, 120.0, 130.0, 140.0]", "[0.4, 0.6, 0.8, 1.0]", "jobs = 2\n"));
  SpawnSpec spec;
  spec.argv = {LPBF_BINARY, "campaign", "run", "d.toml", "--db", "c.db", "--quiet"};
  spec.env = child_environment({{"FAKE_SOLVER_SLEEP", "0.05"}});
  spec.cwd = dir;
  spec.stderr_file = dir / "manager.err";
  auto manager = Child::spawn(spec);
  for (int i = 0; i < 300 && try_count(dir / "c.db", "SELECT count(*) FROM attempt") <= 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  int reads = 0;
  long seen_during_held_read = -1;
  std::optional<ExitInfo> done;
  while (!(done = manager.poll())) {
    const auto st = run_lpbf({"campaign", "status", "--db", "c.db", "--json"}, dir);
    ASSERT_EQ(st.code, 0) << st.err;
    const auto q = run_lpbf({"query", "--db", "c.db", "--format", "csv", "SELECT count(*) FROM results"}, dir);
    ASSERT_EQ(q.code, 0) << q.err;
    ++reads;
    if (seen_during_held_read < 0) {
      // Hold a read transaction for a while; the writer must keep committing meanwhile.
      auto reader = open_reader((dir / "c.db").string());
      reader->exec("BEGIN");
      const long at_start = reader->scalar_int("SELECT count(*) FROM attempt");
      std::this_thread::sleep_for(std::chrono::milliseconds(400));
      reader->exec("COMMIT");
      seen_during_held_read = count(dir / "c.db", "SELECT count(*) FROM attempt") - at_start;
    }
  }
  EXPECT_EQ(done->exit_code, 0) << read(dir / "manager.err");
  EXPECT_GE(reads, 2);
  EXPECT_GT(seen_during_held_read, 0);
  EXPECT_EQ(count(dir / "c.db", "SELECT count(*) FROM results"), 20);
}
