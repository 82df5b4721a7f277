#include "campaign/store/campaign_store.hpp"

#include <unistd.h>

#include <fmt/core.h>

#include "campaign/store/database.hpp"
#include "campaign/store/summary_columns.hpp"
#include "lpbf_version.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"

namespace lpbf::campaign {

using nlohmann::json;

namespace {

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  const auto b = s.find_first_not_of(" \t\n");
  return b == std::string::npos ? "" : s.substr(b);
}

// An id that names a campaign row, or SQL NULL for none (0).
Stmt& bind_campaign(Stmt& s, int i, std::int64_t campaign_id) {
  return campaign_id > 0 ? s.bind(i, campaign_id) : s.bind_null(i);
}

// The scene's value of a typed case_ column, or NULL where the scene has no number there.
void bind_axis(Stmt& s, int i, const json& scene, const CaseAxis& axis) {
  const std::string dotted = axis.key;
  const auto dot = dotted.find('.');
  const auto table = dotted.substr(0, dot), key = dotted.substr(dot + 1);
  if (!scene.contains(table) || !scene[table].contains(key)) {
    s.bind_null(i);
    return;
  }
  const json& v = scene[table][key];
  if (!v.is_number()) s.bind_null(i);
  else if (axis.integer) s.bind(i, v.get<std::int64_t>());
  else s.bind(i, v.get<double>());
}

std::string insert_case_sql() {
  std::string cols = "case_id, key_json, solver_identity, bed_id", marks = "?,?,?,?";
  for (const auto& a : case_axes()) cols += std::string(", ") + a.column, marks += ",?";
  return fmt::format("INSERT OR IGNORE INTO case_({}, created_utc) VALUES ({},?)", cols, marks);
}

}  // namespace

std::string engine_version() { return fmt::format("lpbf {} ({})", kVersion, kGitDescribe); }

CampaignStore::CampaignStore(const std::string& path) : db_(open_writer(path)), path_(path) {}
CampaignStore::~CampaignStore() = default;

std::int64_t CampaignStore::register_batch(const BatchRecord& b, const std::vector<PlannedCase>& planned) {
  const Design& d = *b.design;
  Stmt(*db_, "INSERT OR IGNORE INTO campaign(name, description, created_utc) VALUES (?, ?, ?)")
      .bind(1, d.name).bind(2, d.description).bind(3, utc_now()).run();
  const std::int64_t id = campaign_id(d.name);
  Stmt(*db_,
       "INSERT INTO design(campaign_id, batch, design_path, design_toml, base_scene_json, fingerprint, sampler, samples, "
       "sobol_offset, seed, scramble, policy, retries, timeout_s, solver_json, solver_identity, added_utc) "
       "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)")
      .bind(1, id).bind(2, b.batch).bind(3, b.design_path).bind(4, b.design_toml)
      .bind(5, io::canonical_dump(d.base_scene)).bind(6, b.fingerprint).bind(7, sampler_name(d.sampler))
      .bind(8, b.generated).bind(9, static_cast<std::int64_t>(b.sobol_offset)).bind(10, static_cast<std::int64_t>(d.seed))
      .bind(11, d.scramble ? 1 : 0).bind(12, policy_name(d.exec.policy)).bind(13, d.exec.retries)
      .bind(14, d.exec.timeout_s).bind(15, json(b.solver_command).dump()).bind(16, b.solver_identity).bind(17, utc_now())
      .run();
  Stmt fac(*db_, "INSERT INTO factor(campaign_id, batch, position, key, levels_json, lower, upper, scale, count) VALUES (?,?,?,?,?,?,?,?,?)");
  for (std::size_t i = 0; i < d.factors.size(); ++i) {
    const auto& f = d.factors[i];
    fac.bind(1, id).bind(2, b.batch).bind(3, static_cast<int>(i)).bind(4, f.key);
    if (f.levels.empty()) fac.bind_null(5);
    else fac.bind(5, json(f.levels).dump());
    if (f.has_range) fac.bind(6, f.lo).bind(7, f.hi);
    else fac.bind_null(6).bind_null(7);
    fac.bind(8, f.log_scale ? "log" : "linear");
    if (f.count) fac.bind(9, f.count);
    else fac.bind_null(9);
    fac.run();
  }
  Stmt ins_case(*db_, insert_case_sql());
  Stmt ins_point(*db_, "INSERT INTO point(campaign_id, point_index, batch, values_json, case_id, dropped_by) VALUES (?,?,?,?,?,?)");
  Stmt last(*db_, "SELECT coalesce(max(point_index), 0) FROM point WHERE campaign_id = ?");
  last.bind(1, id).step();
  const auto next = last.i64(0);
  last.reset();
  const auto now = utc_now();
  for (std::size_t i = 0; i < planned.size(); ++i) {
    const auto& p = planned[i];
    if (!p.case_id.empty()) {
      ins_case.bind(1, p.case_id).bind(2, p.key_text).bind(3, b.solver_identity);
      if (p.bed_id.empty()) ins_case.bind_null(4);
      else ins_case.bind(4, p.bed_id);
      int c = 5;
      for (const auto& a : case_axes()) bind_axis(ins_case, c++, p.scene, a);
      ins_case.bind(c, now).run();
    }
    ins_point.bind(1, id).bind(2, next + static_cast<std::int64_t>(i) + 1).bind(3, b.batch).bind(4, p.values.dump());
    if (p.case_id.empty()) ins_point.bind_null(5).bind(6, p.dropped_by);
    else ins_point.bind(5, p.case_id).bind_null(6);
    ins_point.run();
  }
  return id;
}

std::int64_t CampaignStore::campaign_id(const std::string& name) {
  const auto id = reader().campaign_id(name);
  if (!id) throw Error(fmt::format("{}: no campaign named '{}'", path_, name));
  return *id;
}

std::vector<QueueEntry> CampaignStore::queue(std::int64_t campaign_id) {
  Stmt s(*db_,
         "SELECT p.case_id, min(p.point_index) AS first, c.key_json, coalesce(c.bed_id, ''), "
         "  EXISTS (SELECT 1 FROM result r WHERE r.case_id = p.case_id), "
         "  (SELECT count(*) FROM attempt a WHERE a.case_id = p.case_id AND a.status IN ('failed','crashed','timeout','nonfinite')), "
         "  (SELECT values_json FROM point q WHERE q.campaign_id = p.campaign_id AND q.case_id = p.case_id ORDER BY point_index LIMIT 1) "
         "FROM point p JOIN case_ c ON c.case_id = p.case_id WHERE p.campaign_id = ? GROUP BY p.case_id ORDER BY first");
  s.bind(1, campaign_id);
  std::vector<QueueEntry> out;
  while (s.step()) {
    QueueEntry e;
    e.case_id = s.text(0);
    e.finished = s.i64(4) != 0;
    e.failures = static_cast<int>(s.i64(5));
    if (!e.finished) {
      e.scene = json::parse(s.text(2)).at("scene");
      e.bed_id = s.text(3);
      e.values = json::parse(s.text(6));
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<RunningAttempt> CampaignStore::running_attempts() {
  Stmt s(*db_, "SELECT attempt_id, case_id, workdir, host, coalesce(pid, 0), coalesce(pid_start_ticks, 0) FROM attempt WHERE status = 'running'");
  std::vector<RunningAttempt> out;
  while (s.step())
    out.push_back({s.i64(0), s.text(1), s.text(2), s.text(3), static_cast<pid_t>(s.i64(4)), static_cast<unsigned long long>(s.i64(5))});
  return out;
}

void CampaignStore::forget_running_beds() { Stmt(*db_, "DELETE FROM bed WHERE status = 'running'").run(); }

std::vector<std::string> CampaignStore::close_dead_runs() {
  std::vector<std::string> dead;
  {
    Stmt s(*db_, "SELECT coalesce(pid, 0), host, heartbeat_utc FROM run WHERE finished_utc IS NULL ORDER BY run_id");
    while (s.step()) dead.push_back(fmt::format("pid {} on {}, last heartbeat {}", s.i64(0), s.text(1), s.text(2)));
  }
  Stmt(*db_, "UPDATE run SET finished_utc = heartbeat_utc, outcome = 'died' WHERE finished_utc IS NULL").run();
  return dead;
}

std::optional<std::pair<std::string, std::string>> CampaignStore::built_bed(const std::string& bed_id) {
  Stmt s(*db_, "SELECT path, sha256 FROM bed WHERE bed_id = ? AND status = 'ok'");
  s.bind(1, bed_id);
  if (!s.step()) return std::nullopt;
  return std::pair(s.text(0), s.text(1));
}

void CampaignStore::begin_bed(const std::string& bed_id, const std::string& inputs_json, const std::string& workdir) {
  Stmt(*db_, "INSERT OR REPLACE INTO bed(bed_id, inputs_json, status, workdir, host, started_utc) VALUES (?,?,'running',?,?,?)")
      .bind(1, bed_id).bind(2, inputs_json).bind(3, workdir).bind(4, hostname()).bind(5, utc_now()).run();
}

void CampaignStore::record_bed(const Outcome& o) {
  Stmt s(*db_,
         "UPDATE bed SET status = ?, reason = ?, path = ?, bytes = ?, sha256 = ?, stdout_json = ?, exit_code = ?, term_signal = ?, "
         "wall_s = ?, stderr_tail = ?, finished_utc = ? WHERE bed_id = ?");
  s.bind(1, to_string(o.status)).bind(2, o.reason);
  const Artifact* bed = nullptr;
  for (const auto& a : o.artifacts)
    if (a.kind == "bed.h5") bed = &a;
  if (bed) s.bind(3, bed->path).bind(4, bed->bytes).bind(5, bed->sha256);
  else s.bind_null(3).bind_null(4).bind_null(5);
  const auto out = trim(o.summary_text);
  if (json::accept(out)) s.bind(6, out);
  else s.bind_null(6);
  s.bind(7, o.exit.exit_code).bind(8, o.exit.term_signal).bind(9, o.exit.wall_s).bind(10, o.stderr_tail).bind(11, utc_now()).bind(12, o.id);
  s.run();
}

int CampaignStore::next_attempt_no(const std::string& case_id) {
  Stmt s(*db_, "SELECT coalesce(max(attempt_no), 0) + 1 FROM attempt WHERE case_id = ?");
  s.bind(1, case_id).step();
  return static_cast<int>(s.i64(0));
}

std::int64_t CampaignStore::begin_attempt(const AttemptStart& a) {
  const bool finished = a.status != AttemptStatus::Running;
  Stmt s(*db_,
         "INSERT INTO attempt(case_id, attempt_no, campaign_id, status, reason, workdir, host, worker, threads, started_utc, "
         "finished_utc, solver_command_json, solver_version, solver_binary_sha256, scene_sha256, seed, engine_version) "
         "VALUES (?,?,?,?,?,?,?,0,?,?,?,?,?,?,?,?,?)");
  const auto now = utc_now();
  s.bind(1, a.case_id).bind(2, a.attempt_no).bind(3, a.campaign_id).bind(4, to_string(a.status)).bind(5, a.reason)
      .bind(6, a.workdir).bind(7, a.host).bind(8, a.threads).bind(9, now);
  if (finished) s.bind(10, now);
  else s.bind_null(10);
  s.bind(11, json(a.command).dump()).bind(12, a.solver_version).bind(13, a.solver_binary_sha256).bind(14, a.scene_sha256)
      .bind(15, a.seed).bind(16, engine_version()).run();
  return db_->last_insert_id();
}

void CampaignStore::record_started(const Started& s) {
  Stmt(*db_, "UPDATE attempt SET pid = ?, pid_start_ticks = ?, host = ?, worker = ? WHERE attempt_id = ? AND status = 'running'")
      .bind(1, static_cast<std::int64_t>(s.pid)).bind(2, static_cast<std::int64_t>(s.pid_start_ticks)).bind(3, s.host)
      .bind(4, s.worker).bind(5, s.attempt_id).run();
}

void CampaignStore::record_attempt(const Outcome& o) {
  Stmt up(*db_,
          "UPDATE attempt SET status = ?, reason = ?, exit_code = ?, term_signal = ?, wall_s = ?, cpu_user_s = ?, cpu_sys_s = ?, "
          "max_rss_kB = ?, stderr_tail = ?, finished_utc = ?, host = ?, worker = ?, pid = coalesce(nullif(?, 0), pid), "
          "pid_start_ticks = coalesce(nullif(?, 0), pid_start_ticks) WHERE attempt_id = ?");
  up.bind(1, to_string(o.status)).bind(2, o.reason);
  if (o.have_exit) {
    if (o.exit.term_signal) up.bind_null(3).bind(4, o.exit.term_signal);
    else up.bind(3, o.exit.exit_code).bind_null(4);
    up.bind(5, o.exit.wall_s).bind(6, o.exit.user_s).bind(7, o.exit.sys_s).bind(8, static_cast<std::int64_t>(o.exit.max_rss_kB));
  } else {
    up.bind_null(3).bind_null(4).bind_null(5).bind_null(6).bind_null(7).bind_null(8);
  }
  up.bind(9, o.stderr_tail).bind(10, utc_now()).bind(11, o.host).bind(12, o.worker).bind(13, static_cast<std::int64_t>(o.pid))
      .bind(14, static_cast<std::int64_t>(o.pid_start_ticks)).bind(15, o.attempt_id);
  up.run();
  if (!has_result(o.status)) return;
  const json s = json::parse(o.summary_text);
  std::string cols = "case_id, attempt_id, status", marks = "?, ?, ?";
  for (const auto& c : summary_columns()) cols += std::string(", ") + c.column, marks += ", ?";
  Stmt ins(*db_, fmt::format("INSERT INTO result({}, summary_json) VALUES ({}, ?) ON CONFLICT(case_id) DO NOTHING", cols, marks));
  ins.bind(1, o.id).bind(2, o.attempt_id).bind(3, to_string(o.status));
  int i = 4;
  for (const auto& c : summary_columns()) {
    const json v = summary_value(s, c);
    if (v.is_null()) ins.bind_null(i);
    else if (c.type == 'J') ins.bind(i, v.dump());
    else if (c.type == 'T') ins.bind(i, v.is_string() ? v.get<std::string>() : v.dump());
    else if (c.type == 'I' && v.is_number()) ins.bind(i, v.get<std::int64_t>());
    else if (v.is_number()) ins.bind(i, v.get<double>());
    else ins.bind_null(i);
    ++i;
  }
  ins.bind(i, s.dump()).run();
  Stmt art(*db_, "INSERT OR REPLACE INTO artifact(case_id, kind, path, bytes, sha256) VALUES (?,?,?,?,?)");
  for (const auto& a : o.artifacts) art.bind(1, o.id).bind(2, a.kind).bind(3, a.path).bind(4, a.bytes).bind(5, a.sha256).run();
}

std::int64_t CampaignStore::begin_run(std::int64_t campaign_id, int jobs, int mpi_ranks) {
  Stmt(*db_, "INSERT INTO run(campaign_id, host, pid, jobs, mpi_ranks, started_utc, heartbeat_utc) VALUES (?,?,?,?,?,?,?)")
      .bind(1, campaign_id).bind(2, hostname()).bind(3, static_cast<std::int64_t>(::getpid())).bind(4, jobs)
      .bind(5, mpi_ranks).bind(6, utc_now()).bind(7, utc_now()).run();
  return db_->last_insert_id();
}

void CampaignStore::heartbeat(std::int64_t run_id) {
  Stmt(*db_, "UPDATE run SET heartbeat_utc = ? WHERE run_id = ?").bind(1, utc_now()).bind(2, run_id).run();
}

void CampaignStore::finish_run(std::int64_t run_id, const std::string& outcome) {
  Stmt(*db_, "UPDATE run SET finished_utc = ?, heartbeat_utc = ?, outcome = ? WHERE run_id = ?")
      .bind(1, utc_now()).bind(2, utc_now()).bind(3, outcome).bind(4, run_id).run();
}

void CampaignStore::checkpoint() { db_->exec("PRAGMA wal_checkpoint(TRUNCATE)"); }

std::int64_t CampaignStore::begin_calibration(const CalibrationStart& c) {
  Stmt(*db_,
       "INSERT INTO calibration(name, calibration_path, calibration_toml, data_path, data_sha256, mode, algorithm, status, "
       "started_utc) VALUES (?,?,?,?,?,?,?,'running',?)")
      .bind(1, c.name).bind(2, c.calibration_path).bind(3, c.calibration_toml).bind(4, c.data_path)
      .bind(5, c.data_sha256).bind(6, c.mode).bind(7, c.algorithm).bind(8, utc_now()).run();
  return db_->last_insert_id();
}

void CampaignStore::record_calibration_eval(std::int64_t calibration_id, int iter, const json& params, const json& simulated,
                                            double chi2, bool on_surrogate, const std::vector<std::string>& case_ids) {
  Stmt st(*db_,
          "INSERT INTO calib_eval(calibration_id, iter, params_json, simulated_json, chi2, on_surrogate, case_ids_json) "
          "VALUES (?,?,?,?,?,?,?)");
  st.bind(1, calibration_id).bind(2, iter).bind(3, params.dump()).bind(4, simulated.dump()).bind(5, chi2).bind(6, on_surrogate ? 1 : 0);
  if (case_ids.empty()) st.bind_null(7);
  else st.bind(7, json(case_ids).dump());
  st.run();
}

void CampaignStore::finish_calibration(std::int64_t calibration_id, const json& result, std::int64_t campaign_id,
                                       int solver_evaluations, std::size_t solver_cases) {
  Stmt st(*db_,
          "UPDATE calibration SET status = 'done', chi2 = ?, solver_evaluations = ?, solver_cases = ?, result_json = ?, "
          "campaign_id = ?, finished_utc = ? WHERE calibration_id = ?");
  st.bind(1, result.at("chi2").get<double>()).bind(2, solver_evaluations).bind(3, static_cast<std::int64_t>(solver_cases))
      .bind(4, result.dump());
  bind_campaign(st, 5, campaign_id).bind(6, utc_now()).bind(7, calibration_id).run();
}

void CampaignStore::fail_calibration(std::int64_t calibration_id, const std::string& reason, std::int64_t campaign_id) {
  Stmt st(*db_, "UPDATE calibration SET status = 'failed', reason = ?, campaign_id = ?, finished_utc = ? WHERE calibration_id = ?");
  st.bind(1, reason);
  bind_campaign(st, 2, campaign_id).bind(3, utc_now()).bind(4, calibration_id).run();
}

std::int64_t CampaignStore::save_surrogate(const SurrogateRecord& m) {
  Stmt s(*db_,
         "INSERT INTO surrogate(campaign_id, kind, inputs_json, response, training_sha256, training_points, hyper_json, "
         "cv_folds, cv_rmse, cv_relative_rmse, cv_json, model_json, created_utc) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)");
  bind_campaign(s, 1, m.campaign_id);
  s.bind(2, m.kind).bind(3, m.inputs_json).bind(4, m.response).bind(5, m.training_sha256).bind(6, m.training_points)
      .bind(7, m.hyper_json);
  const json& cv = m.cross_validation;
  if (cv.is_object())
    s.bind(8, cv.at("folds").get<int>()).bind(9, cv.at("rmse").get<double>()).bind(10, cv.at("relative_rmse").get<double>()).bind(11, cv.dump());
  else s.bind_null(8).bind_null(9).bind_null(10).bind_null(11);
  s.bind(12, m.model_json).bind(13, m.created_utc).run();
  return db_->last_insert_id();
}

}  // namespace lpbf::campaign
