// A full disk while a campaign writes its database (issue 9). A file-size limit stands for the
// full disk (RLIMIT_FSIZE, SIGXFSZ ignored: writes past the limit fail with EFBIG, which
// SQLite reports as a full disk). What is already stored must survive, the database must stay
// consistent, and the same command without the limit must finish the campaign.
#include <sys/wait.h>

#include <cstdlib>

#include <gtest/gtest.h>

#include "tests/campaign/helpers.hpp"

namespace lpbf::campaign::test {

TEST(FullDisk, ADatabaseThatCannotGrowFailsCleanlyAndKeepsEverythingStored) {
  const auto dir = scratch("full-disk");
  write_scene(dir);
  write(dir / "a.toml", design("first", "[100.0, 150.0]", "[0.6, 0.9]"));
  auto r = run_lpbf({"campaign", "run", "a.toml", "--db", "c.db", "--quiet"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto before = rows(dir / "c.db", "SELECT case_id, melt_depth_m FROM results ORDER BY case_id");
  ASSERT_EQ(before.size(), 4u);

  // 16 levels x 8 = 128 new points: far more than 32 KiB of WAL, so the limit is hit mid-run.
  write(dir / "b.toml", design("second", "[60.0, 70.0, 80.0, 90.0, 110.0, 120.0, 130.0, 140.0, 160.0, 170.0, 180.0, "
                                         "190.0, 200.0, 210.0, 220.0, 230.0]",
                               "[0.3, 0.4, 0.5, 0.7, 0.8, 1.0, 1.1, 1.2]"));
  const std::string cmd = "cd " + dir.string() + " && (ulimit -f 32; trap '' XFSZ; exec " + LPBF_BINARY +
                          " campaign run b.toml --db c.db --quiet) > limited.out 2> limited.err";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  const std::string err = read(dir / "limited.err");
  EXPECT_NE(WEXITSTATUS(status), 0) << "the campaign did not notice the full disk: " << err;
  EXPECT_TRUE(err.find("full") != std::string::npos || err.find("disk") != std::string::npos ||
              err.find("I/O") != std::string::npos)
      << err;

  // Consistent, and nothing already stored lost.
  r = run_lpbf({"db", "check", "--db", "c.db"}, dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(rows(dir / "c.db", "SELECT r.case_id, r.melt_depth_m FROM campaign_results r WHERE r.campaign = 'first' "
                                "ORDER BY r.case_id"),
            before);

  // With room again the same command finishes the campaign.
  r = run_lpbf({"campaign", "run", "b.toml", "--db", "c.db", "--quiet"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(count(dir / "c.db", "SELECT count(*) FROM campaign_results WHERE campaign = 'second'"), 128);
  fs::remove_all(dir);
}

}  // namespace lpbf::campaign::test
