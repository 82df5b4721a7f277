// The store's own rules: attempt statuses as the schema spells them, attempt numbers that
// continue per case, and a writer that refuses what it was not given.
#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "campaign/store/attempt_status.hpp"
#include "campaign/store/campaign_store.hpp"
#include "campaign/store/database.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {
namespace {

std::string schema_text() {
  std::ifstream in(std::string(LPBF_SCHEMA_DIR) + "/001_init.sql");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(AttemptStatus, NamesAreExactlyThoseTheAttemptTableAllows) {
  // The CHECK constraint of attempt.status in the first migration.
  const std::string all = schema_text();
  const auto table = all.find("CREATE TABLE attempt");
  ASSERT_NE(table, std::string::npos);
  const std::string sql = all.substr(table);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(sql, m, std::regex(R"(status\s+TEXT NOT NULL CHECK \(status IN\s*\(([^)]*)\)\))")));
  std::vector<std::string> allowed;
  const std::string list = m[1];
  const std::regex quoted("'([a-z]+)'");
  for (std::sregex_iterator it(list.begin(), list.end(), quoted), end; it != end; ++it) allowed.push_back((*it)[1]);
  std::vector<std::string> ours;
  for (auto s : {AttemptStatus::Running, AttemptStatus::Ok, AttemptStatus::Diverged, AttemptStatus::Failed, AttemptStatus::Crashed,
                 AttemptStatus::Timeout, AttemptStatus::Nonfinite, AttemptStatus::Lost, AttemptStatus::Cancelled}) {
    ours.push_back(to_string(s));
    EXPECT_EQ(parse_attempt_status(to_string(s)), s);
  }
  EXPECT_EQ(ours, allowed);
  EXPECT_THROW(parse_attempt_status("OK"), Error);
  EXPECT_TRUE(has_result(AttemptStatus::Diverged));
  EXPECT_FALSE(has_result(AttemptStatus::Lost));
}

TEST(CampaignStore, AnInMemoryStoreHasTheSchemaAndRefusesAnUnknownCampaign) {
  CampaignStore store(kInMemory);
  auto rd = store.reader();
  EXPECT_TRUE(rd.campaigns().empty());
  EXPECT_TRUE(rd.has_surrogates_table());
  EXPECT_THROW(store.campaign_id("nowhere"), Error);
  EXPECT_THROW(rd.require_campaign("nowhere"), Error);
  // The results view carries every typed case_ column under its own name.
  const auto cols = rd.results_columns();
  for (const auto& a : case_axes())
    if (std::string(a.key) != "powder.seed")
      EXPECT_NE(std::find(cols.begin(), cols.end(), a.column), cols.end()) << a.column;
}

}  // namespace
}  // namespace lpbf::campaign
