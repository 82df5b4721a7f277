#include "campaign/store/results_reader.hpp"

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "campaign/store/database.hpp"
#include "campaign/store/user_query.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

using nlohmann::json;

namespace {

std::optional<std::string> opt_text(const Stmt& s, int c) { return s.is_null(c) ? std::nullopt : std::optional(s.text(c)); }
std::optional<std::int64_t> opt_i64(const Stmt& s, int c) { return s.is_null(c) ? std::nullopt : std::optional(s.i64(c)); }
std::optional<double> opt_f64(const Stmt& s, int c) { return s.is_null(c) ? std::nullopt : std::optional(s.f64(c)); }

}  // namespace

ResultsReader::ResultsReader(const std::string& path) : owned_(open_reader(path)), db_(owned_.get()) {}
ResultsReader::ResultsReader(Db& db) : db_(&db) {}
ResultsReader::~ResultsReader() = default;
ResultsReader::ResultsReader(ResultsReader&&) noexcept = default;

std::vector<CampaignRef> ResultsReader::campaigns(const std::string& only) {
  Stmt s(*db_, "SELECT campaign_id, name FROM campaign WHERE ?1 = '' OR name = ?1 ORDER BY campaign_id");
  s.bind(1, only);
  std::vector<CampaignRef> out;
  while (s.step()) out.push_back({s.i64(0), s.text(1)});
  return out;
}

std::optional<std::int64_t> ResultsReader::campaign_id(const std::string& name) {
  Stmt s(*db_, "SELECT campaign_id FROM campaign WHERE name = ?");
  s.bind(1, name);
  if (!s.step()) return std::nullopt;
  return s.i64(0);
}

void ResultsReader::require_campaign(const std::string& name) {
  std::vector<std::string> known;
  for (const auto& c : campaigns()) {
    if (c.name == name) return;
    known.push_back("'" + c.name + "'");
  }
  throw Error(fmt::format("{}: no campaign named '{}'; {}", db_->path(), name,
                          known.empty() ? std::string("the database holds no campaign yet")
                                        : fmt::format("campaigns in it: {}", fmt::join(known, ", "))));
}

BatchSummary ResultsReader::batches(const std::string& campaign) {
  Stmt s(*db_,
         "SELECT count(*), coalesce(max(d.batch), -1), coalesce(sum(CASE WHEN d.sampler = 'sobol' THEN d.samples ELSE 0 END), 0) "
         "FROM design d JOIN campaign c ON c.campaign_id = d.campaign_id WHERE c.name = ?");
  s.bind(1, campaign).step();
  return {s.i64(0), static_cast<int>(s.i64(1)), static_cast<std::uint64_t>(s.i64(2))};
}

std::vector<std::string> ResultsReader::fingerprints(const std::string& campaign) {
  Stmt s(*db_, "SELECT d.fingerprint FROM design d JOIN campaign c ON c.campaign_id = d.campaign_id WHERE c.name = ?");
  s.bind(1, campaign);
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.text(0));
  return out;
}

std::set<std::string> ResultsReader::case_ids(const std::string& campaign) {
  Stmt s(*db_, "SELECT p.case_id FROM point p JOIN campaign c ON c.campaign_id = p.campaign_id WHERE c.name = ? AND p.case_id IS NOT NULL");
  s.bind(1, campaign);
  std::set<std::string> out;
  while (s.step()) out.insert(s.text(0));
  return out;
}

std::optional<std::string> ResultsReader::design_toml(const std::string& campaign, int batch) {
  Stmt s(*db_, "SELECT d.design_toml FROM design d JOIN campaign c ON c.campaign_id = d.campaign_id WHERE c.name = ? AND d.batch = ?");
  s.bind(1, campaign).bind(2, batch);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

PointCounts ResultsReader::point_counts(std::int64_t campaign_id) {
  Stmt s(*db_, "SELECT count(*), count(case_id), count(DISTINCT case_id) FROM point WHERE campaign_id = ?");
  s.bind(1, campaign_id).step();
  return {s.i64(0), s.i64(1), s.i64(2)};
}

std::vector<std::pair<std::string, std::int64_t>> ResultsReader::case_states(std::int64_t campaign_id) {
  Stmt s(*db_,
         "WITH cs AS (SELECT DISTINCT case_id FROM point WHERE campaign_id = ? AND case_id IS NOT NULL) "
         "SELECT coalesce(r.status, CASE WHEN la.status IN ('lost','cancelled') OR la.status IS NULL THEN 'queued' "
         "ELSE la.status END) AS state, count(*) FROM cs LEFT JOIN result r ON r.case_id = cs.case_id "
         "LEFT JOIN latest_attempt la ON la.case_id = cs.case_id GROUP BY state");
  s.bind(1, campaign_id);
  std::vector<std::pair<std::string, std::int64_t>> out;
  while (s.step()) out.emplace_back(s.text(0), s.i64(1));
  return out;
}

std::vector<double> ResultsReader::result_walls_s(std::int64_t campaign_id) {
  Stmt s(*db_,
         "SELECT a.wall_s FROM result r JOIN attempt a ON a.attempt_id = r.attempt_id "
         "WHERE a.wall_s IS NOT NULL AND r.case_id IN (SELECT case_id FROM point WHERE campaign_id = ?) ORDER BY a.wall_s");
  s.bind(1, campaign_id);
  std::vector<double> out;
  while (s.step()) out.push_back(s.f64(0));
  return out;
}

std::optional<RunRecord> ResultsReader::latest_run(std::int64_t campaign_id) {
  Stmt s(*db_, "SELECT host, pid, jobs, mpi_ranks, started_utc, heartbeat_utc, finished_utc, coalesce(outcome, '') FROM run "
               "WHERE campaign_id = ? ORDER BY run_id DESC LIMIT 1");
  s.bind(1, campaign_id);
  if (!s.step()) return std::nullopt;
  return RunRecord{s.text(0), s.i64(1), s.i64(2), s.i64(3), s.text(4), s.text(5), opt_text(s, 6), s.text(7)};
}

std::vector<FailureRecord> ResultsReader::failures(std::int64_t campaign_id) {
  Stmt s(*db_,
         "SELECT la.case_id, la.status, coalesce(la.reason, ''), la.exit_code, la.term_signal, la.attempt_no, la.workdir, "
         "coalesce(la.stderr_tail, ''), (SELECT values_json FROM point p WHERE p.case_id = la.case_id AND p.campaign_id = ?1 "
         "ORDER BY point_index LIMIT 1) FROM latest_attempt la "
         "WHERE la.case_id IN (SELECT case_id FROM point WHERE campaign_id = ?1) "
         "AND la.status IN ('failed','crashed','timeout','nonfinite','diverged') "
         "AND NOT EXISTS (SELECT 1 FROM result r WHERE r.case_id = la.case_id AND r.status = 'ok') ORDER BY la.case_id");
  s.bind(1, campaign_id);
  std::vector<FailureRecord> out;
  while (s.step())
    out.push_back({s.text(0), s.text(1), s.text(2), opt_i64(s, 3), opt_i64(s, 4), s.i64(5), s.text(6), s.text(7),
                   json::parse(s.text(8).empty() ? "{}" : s.text(8))});
  return out;
}

std::set<std::string> ResultsReader::finished_case_ids() {
  Stmt s(*db_, "SELECT case_id FROM result");
  std::set<std::string> out;
  while (s.step()) out.insert(s.text(0));
  return out;
}

std::optional<CaseResult> ResultsReader::result(const std::string& case_id) {
  Stmt s(*db_, "SELECT status, summary_json FROM result WHERE case_id = ?");
  s.bind(1, case_id);
  if (!s.step()) return std::nullopt;
  return CaseResult{s.text(0), json::parse(s.text(1))};
}

std::vector<AttemptRecord> ResultsReader::attempts(const std::string& case_id) {
  Stmt s(*db_, "SELECT attempt_no, status, coalesce(reason, '') FROM attempt WHERE case_id = ? ORDER BY attempt_no");
  s.bind(1, case_id);
  std::vector<AttemptRecord> out;
  while (s.step()) out.push_back({static_cast<int>(s.i64(0)), s.text(1), s.text(2)});
  return out;
}

std::vector<FinishedCase> ResultsReader::ok_cases(std::int64_t campaign_id) {
  Stmt s(*db_,
         "SELECT c.case_id, c.key_json, r.summary_json FROM point p JOIN case_ c ON c.case_id = p.case_id "
         "JOIN result r ON r.case_id = c.case_id WHERE p.campaign_id = ? AND r.status = 'ok' "
         "GROUP BY c.case_id ORDER BY min(p.point_index)");
  s.bind(1, campaign_id);
  std::vector<FinishedCase> out;
  while (s.step()) out.push_back({s.text(0), json::parse(s.text(1)), json::parse(s.text(2))});
  return out;
}

std::vector<StudyCaseRecord> ResultsReader::study_cases(const std::string& campaign) {
  Stmt s(*db_,
         "SELECT p.values_json, p.case_id, r.status, r.summary_json, a.wall_s, a.cpu_user_s + a.cpu_sys_s, a.max_rss_kB, "
         "  (SELECT l.status FROM latest_attempt l WHERE l.case_id = p.case_id), "
         "  coalesce(r.reason, (SELECT l.reason FROM latest_attempt l WHERE l.case_id = p.case_id)) "
         "FROM point p JOIN campaign c ON c.campaign_id = p.campaign_id "
         "LEFT JOIN result r ON r.case_id = p.case_id LEFT JOIN attempt a ON a.attempt_id = r.attempt_id "
         "WHERE c.name = ? AND p.case_id IS NOT NULL ORDER BY p.point_index");
  s.bind(1, campaign);
  std::vector<StudyCaseRecord> out;
  while (s.step()) {
    StudyCaseRecord r;
    r.point = json::parse(s.text(0));
    r.case_id = s.text(1);
    r.result_status = opt_text(s, 2);
    r.summary = r.result_status ? json::parse(s.text(3)) : json(nullptr);
    r.wall_s = opt_f64(s, 4);
    r.cpu_s = opt_f64(s, 5);
    r.max_rss_kB = opt_i64(s, 6);
    r.latest_attempt_status = opt_text(s, 7);
    r.reason = opt_text(s, 8);
    out.push_back(std::move(r));
  }
  return out;
}

Stmt ResultsReader::export_rows(const std::string& campaign) {
  Stmt s(*db_, campaign.empty() ? "SELECT * FROM results ORDER BY power_W, speed_m_per_s, case_id"
                                : "SELECT * FROM campaign_results WHERE campaign = ? ORDER BY point_index");
  if (!campaign.empty()) s.bind(1, campaign);
  return s;
}

std::vector<std::string> ResultsReader::results_columns() {
  Stmt s(*db_, "SELECT name FROM pragma_table_info('results')");
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.text(0));
  return out;
}

Stmt ResultsReader::user_query(const std::string& sql) { return prepare_user_query(*db_, sql); }

bool ResultsReader::has_surrogates_table() {
  return db_->scalar_int("SELECT count(*) FROM sqlite_master WHERE name = 'surrogate'") != 0;
}

std::int64_t ResultsReader::surrogate_count() { return db_->scalar_int("SELECT count(*) FROM surrogate"); }

std::optional<std::string> ResultsReader::surrogate_model_json(std::int64_t model_id) {
  Stmt s(*db_, "SELECT model_json FROM surrogate WHERE model_id = ?");
  s.bind(1, model_id);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

std::optional<std::string> ResultsReader::surrogate_campaign(std::int64_t model_id) {
  Stmt s(*db_, "SELECT k.name FROM surrogate g JOIN campaign k ON k.campaign_id = g.campaign_id WHERE g.model_id = ?");
  s.bind(1, model_id);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

}  // namespace lpbf::campaign
