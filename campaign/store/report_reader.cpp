#include "campaign/store/report_reader.hpp"

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace {

std::optional<double> opt_f64(const Stmt& s, int c) { return s.is_null(c) ? std::nullopt : std::optional<double>(s.f64(c)); }
std::optional<std::int64_t> opt_i64(const Stmt& s, int c) {
  return s.is_null(c) ? std::nullopt : std::optional<std::int64_t>(s.i64(c));
}

bool has_table(Db& db, const char* name) {
  Stmt s(db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?");
  s.bind(1, name);
  return s.step() && s.i64(0) > 0;
}

// A case's final state: its result's status, else its latest attempt's, else not run.
constexpr const char* kFinalStatus = "coalesce(r.status, la.status, 'not run')";

}  // namespace

ReportReader::ReportReader(Db& db, const std::string& campaign) : db_(db), all_(campaign.empty()) {
  Stmt s(db_, "SELECT campaign_id, name, description, created_utc FROM campaign WHERE ?1 = '' OR name = ?1 ORDER BY campaign_id");
  s.bind(1, campaign);
  while (s.step()) {
    ReportCampaign c;
    c.id = s.i64(0);
    c.name = s.text(1);
    c.description = s.text(2);
    c.created_utc = s.text(3);
    campaigns_.push_back(std::move(c));
  }
  if (!campaign.empty() && campaigns_.empty()) {
    std::vector<std::string> names;
    Stmt n(db_, "SELECT name FROM campaign ORDER BY campaign_id");
    while (n.step()) names.push_back(n.text(0));
    throw Error(fmt::format("{}: no campaign '{}' (it holds {})", db_.path(), campaign,
                            names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
  }
  for (auto& c : campaigns_) {
    Stmt b(db_,
           "SELECT batch, design_path, design_toml, sampler, solver_identity, solver_json, added_utc, samples FROM design "
           "WHERE campaign_id = ? ORDER BY batch");
    b.bind(1, c.id);
    while (b.step())
      c.batches.push_back({static_cast<int>(b.i64(0)), b.text(1), b.text(2), b.text(3), b.text(4), b.text(5), b.text(6), b.i64(7)});
    Stmt f(db_, "SELECT key FROM factor WHERE campaign_id = ? AND batch = 0 ORDER BY position");
    f.bind(1, c.id);
    while (f.step()) c.factor_keys.push_back(f.text(0));
    Stmt p(db_, "SELECT count(*), count(dropped_by) FROM point WHERE campaign_id = ?");
    p.bind(1, c.id);
    if (p.step()) {
      c.points = p.i64(0);
      c.dropped = p.i64(1);
    }
    Stmt st(db_, fmt::format("SELECT {} AS final, count(*) FROM (SELECT DISTINCT case_id FROM point WHERE campaign_id = ? AND case_id "
                             "IS NOT NULL) p LEFT JOIN result r ON r.case_id = p.case_id LEFT JOIN latest_attempt la ON "
                             "la.case_id = p.case_id GROUP BY final ORDER BY final = 'ok' DESC, final",
                             kFinalStatus));
    st.bind(1, c.id);
    while (st.step()) c.status_counts.emplace_back(st.text(0), st.i64(1));
    Stmt a(db_, "SELECT count(*), coalesce(sum(wall_s), 0) FROM attempt WHERE campaign_id = ?");
    a.bind(1, c.id);
    if (a.step()) {
      c.attempts = a.i64(0);
      c.attempts_wall_s = a.f64(1);
    }
    Stmt r(db_,
           "SELECT sum((julianday(coalesce(finished_utc, heartbeat_utc)) - julianday(started_utc)) * 86400.0) FROM run "
           "WHERE campaign_id = ?");
    r.bind(1, c.id);
    if (r.step()) c.manager_wall_s = opt_f64(r, 0);
  }
}

std::string ReportReader::scope(const std::string& column) const {
  if (all_) return "";
  std::vector<std::int64_t> ids;
  for (const auto& c : campaigns_) ids.push_back(c.id);
  return fmt::format(" AND {} IN ({})", column, fmt::join(ids, ","));
}

std::vector<ReportCase> ReportReader::cases(const ReportCampaign& k) const {
  Stmt s(db_, fmt::format("SELECT p.case_id, {}, coalesce(r.regime, ''), c.power_W, c.speed_m_per_s, r.melt_depth_m, r.melt_width_m, "
                          "r.max_T_K, c.layer_thickness_m FROM point p JOIN case_ c ON c.case_id = p.case_id "
                          "LEFT JOIN result r ON r.case_id = p.case_id LEFT JOIN latest_attempt la ON la.case_id = p.case_id "
                          "WHERE p.campaign_id = ? ORDER BY p.point_index",
                          kFinalStatus));
  s.bind(1, k.id);
  std::vector<ReportCase> out;
  while (s.step())
    out.push_back({s.text(0), s.text(1), s.text(2), opt_f64(s, 3), opt_f64(s, 4), opt_f64(s, 5), opt_f64(s, 6), opt_f64(s, 7),
                   opt_f64(s, 8)});
  return out;
}

std::vector<ReportFailure> ReportReader::failures() const {
  Stmt s(db_, fmt::format("SELECT min(k.name), p.case_id, {0}, coalesce(r.reason, la.reason, ''), coalesce(la.stderr_tail, ''), "
                          "c.power_W, c.speed_m_per_s, la.wall_s, la.exit_code, la.term_signal, "
                          "(SELECT count(*) FROM attempt a WHERE a.case_id = p.case_id) "
                          "FROM point p JOIN campaign k ON k.campaign_id = p.campaign_id JOIN case_ c ON c.case_id = p.case_id "
                          "LEFT JOIN result r ON r.case_id = p.case_id LEFT JOIN latest_attempt la ON la.case_id = p.case_id "
                          "WHERE {0} NOT IN ('ok', 'not run', 'running'){1} GROUP BY p.case_id ORDER BY min(k.campaign_id), "
                          "min(p.point_index)",
                          kFinalStatus, scope("p.campaign_id")));
  std::vector<ReportFailure> out;
  while (s.step())
    out.push_back({.campaign = s.text(0),
                   .case_id = s.text(1),
                   .status = s.text(2),
                   .reason = s.text(3),
                   .stderr_tail = s.text(4),
                   .power_W = opt_f64(s, 5),
                   .speed_m_per_s = opt_f64(s, 6),
                   .wall_s = opt_f64(s, 7),
                   .exit_code = opt_i64(s, 8),
                   .term_signal = opt_i64(s, 9),
                   .attempts = s.i64(10)});
  return out;
}

std::vector<ReportFields> ReportReader::fields() const {
  Stmt s(db_, fmt::format("SELECT min(k.name), a.case_id, a.kind, a.path, a.bytes, c.power_W, c.speed_m_per_s "
                          "FROM artifact a JOIN case_ c ON c.case_id = a.case_id JOIN point p ON p.case_id = a.case_id "
                          "JOIN campaign k ON k.campaign_id = p.campaign_id WHERE a.kind <> 'summary.json'{} "
                          "GROUP BY a.case_id, a.kind ORDER BY min(k.campaign_id), min(p.point_index), a.kind",
                          scope("p.campaign_id")));
  std::vector<ReportFields> out;
  while (s.step())
    out.push_back({.campaign = s.text(0),
                   .case_id = s.text(1),
                   .kind = s.text(2),
                   .path = s.text(3),
                   .power_W = opt_f64(s, 5),
                   .speed_m_per_s = opt_f64(s, 6),
                   .bytes = s.i64(4)});
  return out;
}

std::vector<ReportSurrogate> ReportReader::surrogates() const {
  std::vector<ReportSurrogate> out;
  if (!has_table(db_, "surrogate")) return out;
  Stmt s(db_, fmt::format("SELECT g.model_id, coalesce(k.name, ''), g.kind, g.response, g.inputs_json, g.model_json, g.created_utc, "
                          "g.training_points, g.cv_rmse, g.cv_relative_rmse FROM surrogate g LEFT JOIN campaign k "
                          "ON k.campaign_id = g.campaign_id WHERE 1{} ORDER BY g.model_id",
                          scope("g.campaign_id")));
  while (s.step())
    out.push_back({.model_id = s.i64(0),
                   .campaign = s.text(1),
                   .kind = s.text(2),
                   .response = s.text(3),
                   .inputs_json = s.text(4),
                   .model_json = s.text(5),
                   .created_utc = s.text(6),
                   .training_points = s.i64(7),
                   .cv_rmse = opt_f64(s, 8),
                   .cv_relative_rmse = opt_f64(s, 9)});
  return out;
}

std::vector<ReportCalibration> ReportReader::calibrations() const {
  std::vector<ReportCalibration> out;
  if (!has_table(db_, "calibration")) return out;
  Stmt s(db_, fmt::format("SELECT l.calibration_id, l.name, coalesce(k.name, ''), l.status, coalesce(l.reason, ''), l.mode, l.algorithm, "
                          "l.calibration_path, l.calibration_toml, l.data_path, coalesce(l.result_json, ''), l.started_utc, "
                          "coalesce(l.finished_utc, ''), l.chi2, l.solver_evaluations FROM calibration l LEFT JOIN campaign k "
                          "ON k.campaign_id = l.campaign_id WHERE 1{} ORDER BY l.calibration_id",
                          scope("l.campaign_id")));
  while (s.step())
    out.push_back({.id = s.i64(0),
                   .name = s.text(1),
                   .campaign = s.text(2),
                   .status = s.text(3),
                   .reason = s.text(4),
                   .mode = s.text(5),
                   .algorithm = s.text(6),
                   .calibration_path = s.text(7),
                   .calibration_toml = s.text(8),
                   .data_path = s.text(9),
                   .result_json = s.text(10),
                   .started_utc = s.text(11),
                   .finished_utc = s.text(12),
                   .chi2 = opt_f64(s, 13),
                   .solver_evaluations = opt_i64(s, 14)});
  return out;
}

std::vector<std::string> ReportReader::accuracy_studies() const {
  // The study writes this description (study.cpp, study_design_toml); its points carry the rung.
  Stmt s(db_, fmt::format("SELECT name FROM campaign WHERE description LIKE 'accuracy study:%'{} ORDER BY campaign_id",
                          scope("campaign_id")));
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.text(0));
  return out;
}

}  // namespace lpbf::campaign
