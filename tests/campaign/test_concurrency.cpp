// Readers never block the writer: status and query run while a campaign writes, and a reader
// holding a read transaction open does not stop the manager from committing. The fake solver's
// gate keeps the manager busy until the reads are done, so the test does not depend on how fast
// the machine (or a sanitizer build) is.
#include <chrono>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "campaign/process.hpp"
#include "campaign/store/database.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using namespace lpbf::campaign::test;

TEST(Concurrency, StatusAndQueryWhileACampaignWrites) {
  const auto dir = scratch("concurrent");
  const auto gate = dir / "gate";
  write_scene(dir);
  write(dir / "d.toml", design("c", "[100.0, 110.0, 120.0, 130.0, 140.0]", "[0.4, 0.6, 0.8, 1.0]", "jobs = 2\n"));
  SpawnSpec spec;
  spec.argv = {LPBF_BINARY, "campaign", "run", "d.toml", "--db", "c.db", "--quiet"};
  spec.env = child_environment({{"FAKE_SOLVER_GATE", gate.string()}});
  spec.cwd = dir;
  spec.stderr_file = dir / "manager.err";
  auto manager = Child::spawn(spec);
  for (int i = 0; i < 3000 && try_count(dir / "c.db", "SELECT count(*) FROM attempt") <= 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GT(try_count(dir / "c.db", "SELECT count(*) FROM attempt"), 0) << read(dir / "manager.err");

  // Two cases are running (held at the gate): status and query work against the live database.
  for (int reads = 0; reads < 2; ++reads) {
    const auto st = run_lpbf({"campaign", "status", "--db", "c.db", "--json"}, dir);
    ASSERT_EQ(st.code, 0) << st.err;
    const auto q = run_lpbf({"query", "--db", "c.db", "--format", "csv", "SELECT count(*) FROM results"}, dir);
    ASSERT_EQ(q.code, 0) << q.err;
    ASSERT_FALSE(manager.poll()) << "the manager finished while its cases were held at the gate";
  }

  // Hold a read transaction, open the gate, and watch the writer commit results meanwhile.
  auto reader = open_reader((dir / "c.db").string());
  reader->exec("BEGIN");
  const long at_start = reader->scalar_int("SELECT count(*) FROM results");
  std::ofstream(gate).put('\n');
  long committed_during_read = 0;
  for (int i = 0; i < 6000 && committed_during_read == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    committed_during_read = count(dir / "c.db", "SELECT count(*) FROM results") - at_start;
  }
  EXPECT_EQ(reader->scalar_int("SELECT count(*) FROM results"), at_start) << "the read transaction saw a later commit";
  reader->exec("COMMIT");
  EXPECT_GT(committed_during_read, 0);

  std::optional<ExitInfo> done;
  while (!(done = manager.poll())) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(done->exit_code, 0) << read(dir / "manager.err");
  EXPECT_EQ(count(dir / "c.db", "SELECT count(*) FROM results"), 20);
}
