// Design inputs that used to crash, exhaust memory or be silently misread: nesting depth,
// point-count limits, non-finite constraints, points files missing a factor, and names with
// terminal control characters. Every refusal is exit 2 with a message naming the culprit.
#include <gtest/gtest.h>

#include "solver/base/sha256.hpp"
#include "campaign/store/sqlite.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using lpbf::sha256_file;
using namespace lpbf::campaign::test;

namespace {

struct Probe19Design : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = scratch(std::string("probe19-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    write_scene(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  // `campaign run` (with `extra` arguments) of `text` as d.toml; exit 2 and every needle in stderr.
  RunResult expect_refused(const std::string& text, const std::vector<std::string>& needles,
                           std::vector<std::string> extra = {"--dry-run"}) {
    write(dir / "d.toml", text);
    std::vector<std::string> args{"campaign", "run", "d.toml", "--db", "x.db"};
    args.insert(args.end(), extra.begin(), extra.end());
    auto r = run_lpbf(args, dir);
    EXPECT_EQ(r.code, 2) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err.substr(0, 2000);
    return r;
  }
};

const std::string kHead = "[campaign]\nname = \"probe\"\nscene = \"scene.toml\"\n";
const std::string kPower = "[[factor]]\nkey = \"laser.power_W\"\nlevels = [100.0, 150.0]\n";

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

std::string constraint(const std::string& expr) { return "[[constraint]]\nexpr = \"" + expr + "\"\nmin = 0.0\n"; }

}  // namespace

// ---- item 5: nesting depth ----------------------------------------------------------------

TEST_F(Probe19Design, Item05_ThirtyThousandNestedParenthesesAreRefusedNotACrash) {
  const auto r = expect_refused(kHead + kPower + constraint(repeat("(", 30000) + "laser.power_W" + repeat(")", 30000)),
                                {"d.toml:8", "constraint expression", "256"});
  EXPECT_LT(r.err.size(), 1000u) << "the expression is abbreviated in the message";
}

TEST_F(Probe19Design, Item05_ThirtyThousandSignsAreRefusedNotACrash) {
  expect_refused(kHead + kPower + constraint(repeat("-", 30000) + "laser.power_W"), {"d.toml:8", "256"});
}

TEST_F(Probe19Design, Item05_AHundredThousandChainedTermsAreRefusedNotACrash) {
  expect_refused(kHead + kPower + constraint("laser.power_W" + repeat(" + 1", 100000)), {"d.toml:8", "256"});
}

TEST_F(Probe19Design, Item05_ModestNestingStillWorks) {
  write(dir / "d.toml", kHead + kPower + constraint(repeat("(", 200) + "laser.power_W" + repeat(")", 200) + " + 1 - -2"));
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--dry-run"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(Probe19Design, Item05_DeeplyNestedTomlIsRefusedNotACrash) {
  const std::string arrays = "a = " + repeat("[", 30000) + repeat("]", 30000) + "\n";
  const std::string tables = "a = " + repeat("{b = ", 30000) + "1" + repeat("}", 30000) + "\n";
  // toml++ bounds the two above itself but not dotted keys, which crashed it at 300 000 parts.
  const std::string header = std::string("[") + repeat("t.", 300000) + "t]\n";
  const std::string key = repeat("t.", 300000) + "t = 1\n";
  for (const auto& deep : {arrays, tables, header, key}) {
    expect_refused(kHead + deep + kPower, {"d.toml:4", "TOML syntax error"});
    write(dir / "s.toml", deep);
    const auto r = run_lpbf({"scene", "s.toml"}, dir);
    EXPECT_EQ(r.code, 2) << r.err.substr(0, 2000);
    EXPECT_NE(r.err.find("s.toml:1: TOML syntax error"), std::string::npos) << r.err.substr(0, 2000);
  }
}

TEST_F(Probe19Design, Item05_BracketsAndDotsInStringsAndCommentsDoNotCountAsNesting) {
  const std::string many = repeat("[{.", 1000);
  write(dir / "d.toml", "[campaign]\nname = \"probe\"\nscene = \"scene.toml\"\ndescription = \"\"\"\n" + many + "\n\\\" " + many +
                            "\"\"\"\n# " + many + "\n\"quoted.key\" = 1\n" + kPower);
  auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--dry-run"}, dir);
  EXPECT_NE(r.err.find("d.toml:8: unknown key 'quoted.key'"), std::string::npos) << r.err.substr(0, 2000);
  write(dir / "d.toml", "[campaign]\nname = \"probe\"\nscene = \"scene.toml\"\ndescription = '" + many + "'  # " + many + "\n" + kPower);
  r = run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--dry-run"}, dir);
  EXPECT_EQ(r.code, 0) << r.err.substr(0, 2000);
}

// ---- item 6: point-count limit ----------------------------------------------------------

TEST_F(Probe19Design, Item06_GridOfABillionPointsIsRefusedBeforeGenerating) {
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nrange = [100.0, 200.0]\ncount = 1000000000\n",
                 {"d.toml", "1000000000 points", "limit of 1000000", "max_points"});
}

TEST_F(Probe19Design, Item06_GridCountProductThatOverflowsIsRefused) {
  std::string f;
  for (const char* k : {"laser.power_W = [100.0, 200.0]", "laser.speed_m_per_s = [0.4, 1.2]", "laser.spot_diameter_m = [50e-6, 90e-6]",
                        "material.absorptivity = [0.3, 0.5]"}) {
    const std::string kv = k;
    const auto eq = kv.find(" = ");
    f += "[[factor]]\nkey = \"" + kv.substr(0, eq) + "\"\nrange = " + kv.substr(eq + 3) + "\ncount = 100000\n";
  }
  expect_refused(kHead + f, {"1e+20 points", "limit of 1000000"});
}

TEST_F(Probe19Design, Item06_LhsOfABillionSamplesIsRefused) {
  expect_refused(kHead + "[[factor]]\nkey = \"laser.power_W\"\nrange = [100.0, 200.0]\n[sampling]\nmethod = \"lhs\"\nsamples = 1000000000\n",
                 {"d.toml:7", "1000000000 points", "limit of 1000000"});
}

TEST_F(Probe19Design, Item06_SamplesOfTenToTheEighteenSaysPointsNotNeedsSamples) {
  const auto r = expect_refused(
      kHead + "[[factor]]\nkey = \"laser.power_W\"\nrange = [100.0, 200.0]\n[sampling]\nmethod = \"sobol\"\nsamples = 1000000000000000000\n",
      {"1000000000000000000 points", "limit of 1000000"});
  EXPECT_EQ(r.err.find("needs samples"), std::string::npos) << r.err;
}

TEST_F(Probe19Design, Item06_MaxPointsIsConfigurable) {
  const std::string grid = kHead + kPower + "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [0.4, 0.6, 0.8]\n[sampling]\n";
  expect_refused(grid + "max_points = 5\n", {"6 points", "limit of 5"});
  write(dir / "d.toml", grid + "max_points = 6\n");
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--dry-run"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  expect_refused(grid + "max_points = 0\n", {"d.toml:11", "max_points", ">= 1"});
}

TEST_F(Probe19Design, Item06_ExtendSamplesAboveTheLimitIsRefusedAndChangesNothing) {
  write(dir / "d.toml", kHead + "[[factor]]\nkey = \"laser.power_W\"\nrange = [100.0, 200.0]\n[sampling]\nmethod = \"lhs\"\nsamples = 2\n"
                                "[execution]\nsolver = [\"" + fake_solver() + "\"]\n");
  ASSERT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--quiet"}, dir).code, 0);
  const auto before = sha256_file(dir / "x.db");
  for (const bool dry : {true, false}) {
    std::vector<std::string> args{"campaign", "extend", "d.toml", "--db", "x.db", "--samples", "2000000", "--quiet"};
    if (dry) args.push_back("--dry-run");
    const auto r = run_lpbf(args, dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("2000000 points"), std::string::npos) << r.err;
  }
  EXPECT_EQ(sha256_file(dir / "x.db"), before);
}

// ---- item 10: non-finite constraint values -------------------------------------------------

TEST_F(Probe19Design, Item10_ConstraintThatDividesByZeroIsAnErrorNamingPointAndExpression) {
  expect_refused(kHead + kPower + "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [0.5]\n" +
                     constraint("laser.power_W / (laser.speed_m_per_s - 0.5)"),
                 {"point 1", "\"laser.power_W\":100.0", "\"laser.speed_m_per_s\":0.5", "laser.power_W / (laser.speed_m_per_s - 0.5)",
                  "d.toml:11", "not a finite number"});
}

TEST_F(Probe19Design, Item10_NonFiniteConstraintBoundsAreRefused) {
  expect_refused(kHead + kPower + "[[constraint]]\nexpr = \"laser.power_W\"\nmin = nan\n", {"d.toml:9", "min", "finite"});
}

// ---- item 11: points files missing a factor -------------------------------------------------

TEST_F(Probe19Design, Item11_PointsCsvMissingAFactorColumnIsRefused) {
  write(dir / "p.csv", "laser.power_W\n120.0\n");
  const std::string grid = kHead + kPower + "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [0.6]\n";
  expect_refused(grid, {"p.csv", "laser.speed_m_per_s", "column"}, {"--dry-run", "--points", "p.csv"});
  write(dir / "q.csv", "laser.speed_m_per_s,laser.power_W,material.absorptivity\n0.7,120.0,0.4\n");
  write(dir / "d.toml", grid);
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--dry-run", "--points", "q.csv"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(Probe19Design, Item11_ListPointsFileMissingFactorColumnsIsRefused) {
  write(dir / "p.csv", "material.absorptivity\n0.4\n");
  expect_refused(kHead + kPower + "[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = [0.6, 0.8]\n"
                                  "[sampling]\nmethod = \"list\"\npoints = \"p.csv\"\n",
                 {"p.csv", "laser.power_W, laser.speed_m_per_s"});
}

// ---- item 25: control characters in names -------------------------------------------------

TEST_F(Probe19Design, Item25_ControlCharactersInCampaignNameAreRefusedAtLoad) {
  const auto r = expect_refused("[campaign]\nname = \"evil\\u001b]0;pwned\\u0007\"\nscene = \"scene.toml\"\n" + kPower,
                                {"d.toml:2", "[campaign] name", "evil\\e]0;pwned\\x07", "control character"});
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  expect_refused(kHead + kPower + "[[constraint]]\nname = \"c\\u009b2J\"\nexpr = \"laser.power_W\"\nmin = 0.0\n",
                 {"d.toml:8", "[[constraint]] name", "c\\u009b2J"});
}

TEST_F(Probe19Design, Item25_StoredNamesAreEscapedWhenPrinted) {
  write(dir / "d.toml", design("plain", "[100.0]", "[0.5]"));
  ASSERT_EQ(run_lpbf({"campaign", "run", "d.toml", "--db", "x.db", "--quiet"}, dir).code, 0);
  {  // a database written before names were checked, or by another tool
    Db db((dir / "x.db").string(), Db::Mode::ReadWrite);
    db.exec("UPDATE campaign SET name = 'evil' || char(27) || ']0;pwned' || char(7) || char(155)");
  }
  const auto status = run_lpbf({"campaign", "status", "--db", "x.db"}, dir);
  EXPECT_EQ(status.code, 0) << status.err;
  EXPECT_NE(status.out.find("evil\\e]0;pwned\\x07\\u009b"), std::string::npos) << status.out;
  const auto query = run_lpbf({"query", "--db", "x.db", "SELECT name FROM campaign"}, dir);
  EXPECT_EQ(query.code, 0) << query.err;
  EXPECT_NE(query.out.find("evil\\e]0;pwned\\x07\\u009b"), std::string::npos) << query.out;
  const auto err = run_lpbf({"campaign", "status", "--db", "x.db", "--campaign", "x\x1b[2J"}, dir);
  EXPECT_EQ(err.code, 2);
  EXPECT_NE(err.err.find("x\\e[2J"), std::string::npos) << err.err;
  for (const auto* out : {&status.out, &status.err, &query.out, &err.err}) {
    EXPECT_EQ(out->find('\x1b'), std::string::npos);
    EXPECT_EQ(out->find('\x07'), std::string::npos);
  }
}
