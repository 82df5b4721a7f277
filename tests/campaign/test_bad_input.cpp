// Bad inputs give a clear error (file:line, key, closest key) and change nothing stored.
#include <gtest/gtest.h>

#include "solver/base/sha256.hpp"
#include "campaign/store/database.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using lpbf::sha256_file;
using namespace lpbf::campaign::test;

namespace {

struct BadInput : ::testing::Test {
  fs::path dir;
  std::string before;
  void SetUp() override {
    dir = scratch(::testing::UnitTest::GetInstance()->current_test_info()->name());
    write_scene(dir);
    write(dir / "good.toml", design("good", "[100.0]", "[0.5]"));
    ASSERT_EQ(run_lpbf({"campaign", "run", "good.toml", "--db", "x.db"}, dir).code, 0);
    before = sha256_file(dir / "x.db");
  }
  // Run `design_text` into the existing database; expect exit 2, an error containing every
  // `needle`, and the database file unchanged byte for byte.
  void expect_refused(const std::string& design_text, const std::vector<std::string>& needles) {
    write(dir / "bad.toml", design_text);
    const auto r = run_lpbf({"campaign", "run", "bad.toml", "--db", "x.db"}, dir);
    EXPECT_EQ(r.code, 2) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    EXPECT_EQ(sha256_file(dir / "x.db"), before);
    EXPECT_FALSE(fs::exists(dir / "x.db-wal") && fs::file_size(dir / "x.db-wal") > 0);
  }
};

const std::string kHead = "[campaign]\nname = \"bad\"\nscene = \"scene.toml\"\n";

}  // namespace

TEST_F(BadInput, UnknownDesignKeyNamesLineAndClosestKey) {
  expect_refused(kHead + "[sampling]\nmethd = \"grid\"\n[[factor]]\nkey = \"laser.power_W\"\nlevels = [1.0]\n",
                 {"bad.toml:5", "methd", "did you mean 'method'"});
}

TEST_F(BadInput, FactorOnAKeyThatDoesNotExist) {
  expect_refused(kHead + "[[factor]]\nkey = \"laser.powr_W\"\nlevels = [100.0]\n", {"bad.toml:5", "laser.powr_W", "laser.power_W"});
}

TEST_F(BadInput, EmptyLevelList) {
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nlevels = []\n", {"bad.toml:6", "laser.power_W", "empty"});
}

TEST_F(BadInput, NegativePowerInLevelsOrRange) {
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nlevels = [100.0, -5.0]\n", {"bad.toml:6", "laser.power_W", "-5", ">= 0"});
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nrange = [-10.0, 100.0]\n[sampling]\nmethod = \"lhs\"\nsamples = 3\n",
                 {"bad.toml:6", "laser.power_W", "out of range"});
}

TEST_F(BadInput, MissingBaseScene) {
  expect_refused("[campaign]\nname = \"bad\"\nscene = \"nowhere.toml\"\n[[factor]]\nkey = \"laser.power_W\"\nlevels = [1.0]\n",
                 {"bad.toml:3", "nowhere.toml", "not found"});
}

TEST_F(BadInput, UnknownKeyInTheBaseScene) {
  write(dir / "scene2.toml", "[laser]\npower_W = 100.0\nsped_m_per_s = 1.0\n");
  expect_refused("[campaign]\nname = \"bad\"\nscene = \"scene2.toml\"\n[[factor]]\nkey = \"laser.power_W\"\nlevels = [1.0]\n",
                 {"scene2.toml:3", "laser.speed_m_per_s"});
}

TEST_F(BadInput, BadSamplerAndConstraint) {
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nlevels = [1.0]\n[sampling]\nmethod = \"lhd\"\n", {"bad.toml:8", "lhs"});
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nlevels = [1.0]\n[[constraint]]\nexpr = \"laser.power_W / laser.sped\"\nmin = 1\n",
                 {"bad.toml:8", "laser.sped", "not a scene key"});
}

TEST_F(BadInput, DatabaseFromANewerSchemaIsRefused) {
  {
    Db db((dir / "x.db").string(), Db::Mode::ReadWrite);
    db.exec("PRAGMA user_version = 99");
  }
  before = sha256_file(dir / "x.db");
  const auto r = run_lpbf({"campaign", "run", "good.toml", "--db", "x.db"}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("schema version 99 is newer"), std::string::npos) << r.err;
  EXPECT_EQ(sha256_file(dir / "x.db"), before);
  const auto q = run_lpbf({"query", "--db", "x.db", "SELECT 1"}, dir);
  EXPECT_EQ(q.code, 2);
  EXPECT_NE(q.err.find("newer"), std::string::npos) << q.err;
}

TEST_F(BadInput, ForeignDatabaseIsRefused) {
  {
    Db db((dir / "other.db").string(), Db::Mode::ReadWrite);
    db.exec("CREATE TABLE t(x)");
  }
  const auto sum = sha256_file(dir / "other.db");
  const auto r = run_lpbf({"campaign", "run", "good.toml", "--db", "other.db"}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not an lpbf campaign database"), std::string::npos) << r.err;
  EXPECT_EQ(sha256_file(dir / "other.db"), sum);
}

TEST(Schema, MigrationsAreEmbeddedAndMatchTheSourceFolder) {
  // The binary carries results_schema/*.sql; a build from a clean clone needs no source path.
  EXPECT_GE(latest_schema_version(), 1);
  EXPECT_TRUE(fs::exists(fs::path(LPBF_SCHEMA_DIR) / "001_init.sql"));
  const auto dir = scratch("schema");
  auto db = open_writer((dir / "s.db").string());
  EXPECT_EQ(db->scalar_int("PRAGMA user_version"), latest_schema_version());
  EXPECT_EQ(db->scalar_int("PRAGMA application_id"), kApplicationId);
  Stmt mode(*db, "PRAGMA journal_mode");
  ASSERT_TRUE(mode.step());
  EXPECT_EQ(mode.text(0), "wal");
  EXPECT_EQ(db->scalar_int("SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND sql LIKE '%STRICT%'"),
            db->scalar_int("SELECT count(*) FROM sqlite_schema WHERE type = 'table'"));
  // Every summary column of the results view exists, with the parameters named by their keys.
  for (const char* c : {"power_W", "speed_m_per_s", "absorptivity", "spacing_m", "melt_depth_m", "alpha_ms", "regime",
                        "energy_balance_error_rel", "cooling_median_K_per_s"})
    EXPECT_EQ(db->scalar_int(std::string("SELECT count(*) FROM pragma_table_info('results') WHERE name = '") + c + "'"), 1) << c;
  // Reopening applies nothing twice.
  db.reset();
  EXPECT_NO_THROW(open_writer((dir / "s.db").string()));
}
