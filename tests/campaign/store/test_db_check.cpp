// `lpbf db check` / `lpbf db snapshot` (issue 9): a healthy campaign database checks clean, a
// snapshot is a self-contained copy with the same rows, and a missing or altered artifact
// file is reported (non-zero exit) without changing the database.
#include <gtest/gtest.h>

#include <fstream>

#include "tests/campaign/helpers.hpp"

namespace lpbf::campaign::test {

namespace {
fs::path run_small_campaign(const std::string& name) {
  const auto dir = scratch(name);
  write_scene(dir);
  write(dir / "design.toml", design(name, "[100.0, 150.0]", "[0.6, 0.9]"));
  const auto r = run_lpbf({"campaign", "run", "design.toml", "--db", "c.db", "--jobs", "2"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return dir;
}
}  // namespace

TEST(DbCheck, HealthyDatabaseAndSnapshot) {
  const auto dir = run_small_campaign("dbcheck-ok");
  auto r = run_lpbf({"db", "check", "--db", "c.db"}, dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("ok"), std::string::npos) << r.out;

  r = run_lpbf({"db", "snapshot", "--db", "c.db", "--out", "share.db"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(rows(dir / "share.db", "SELECT case_id, melt_depth_m FROM results ORDER BY case_id"),
            rows(dir / "c.db", "SELECT case_id, melt_depth_m FROM results ORDER BY case_id"));
  EXPECT_EQ(count(dir / "share.db", "SELECT count(*) FROM results"), 4);
  // The snapshot is one file: no -wal / -shm beside it is needed to read it.
  EXPECT_FALSE(fs::exists(dir / "share.db-wal") && fs::file_size(dir / "share.db-wal") > 0);
  // Refuses to overwrite.
  r = run_lpbf({"db", "snapshot", "--db", "c.db", "--out", "share.db"}, dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("exists"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(DbCheck, MissingAndAlteredArtifactsAreReported) {
  const auto dir = run_small_campaign("dbcheck-bad");
  const auto paths = rows(dir / "c.db", "SELECT path FROM artifact ORDER BY path");
  ASSERT_GE(paths.size(), 2u) << "the campaign recorded no artifacts";
  const long results_before = count(dir / "c.db", "SELECT count(*) FROM results");
  fs::remove(paths[0]);
  {
    // Same size, different bytes: only the checksum can tell.
    std::fstream f(paths[1], std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(0);
    const char c = static_cast<char>(f.peek());
    f.put(c == 'x' ? 'y' : 'x');
  }
  const auto r = run_lpbf({"db", "check", "--db", "c.db", "--json"}, dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("artifact_missing"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("artifact_checksum"), std::string::npos) << r.out;
  EXPECT_EQ(count(dir / "c.db", "SELECT count(*) FROM results"), results_before);
  fs::remove_all(dir);
}

}  // namespace lpbf::campaign::test
