#include "campaign/manager.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/core.h>
#include <fmt/format.h>

#include "campaign/identity.hpp"
#include "campaign/plan.hpp"
#include "campaign/sampling.hpp"
#include "campaign/scene_toml.hpp"
#include "solver/base/sha256.hpp"
#include "campaign/sidecar_dir.hpp"
#include "campaign/store.hpp"
#include "campaign/summary_columns.hpp"
#include "campaign/writer_lock.hpp"
#include "lpbf_version.hpp"
#include "solver/base/error.hpp"
#include "solver/base/duration.hpp"
#include "solver/run/memory_estimate.hpp"
#include "solver/io/scene.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }


std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  const auto b = s.find_first_not_of(" \t\n");
  return b == std::string::npos ? "" : s.substr(b);
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw Error(fmt::format("{}: cannot write", p.string()));
}

// Output the campaign can do without: a closed pipe (`lpbf campaign run ... | head -1`) must
// not stop the cases, so the first failed write silences that stream for the rest of the run.
bool g_stderr_lost = false;

template <class... A>
void say(fmt::format_string<A...> f, A&&... args) {
  if (g_stderr_lost) return;
  const auto text = fmt::format(f, std::forward<A>(args)...);
  if (std::fwrite(text.data(), 1, text.size(), stderr) < text.size()) {
    g_stderr_lost = true;
    std::clearerr(stderr);
  }
}

// A signal disposition for the lifetime of a run, restored on every way out (exceptions too).
class ScopedSignal {
 public:
  ScopedSignal(int sig, void (*handler)(int)) : sig_(sig) {
    struct sigaction sa {};
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sigaction(sig_, &sa, &old_);
  }
  ~ScopedSignal() { sigaction(sig_, &old_, nullptr); }
  ScopedSignal(const ScopedSignal&) = delete;
  ScopedSignal& operator=(const ScopedSignal&) = delete;

 private:
  int sig_;
  struct sigaction old_ {};
};

struct QueuedCase {
  std::string case_id;
  std::string bed_id;
  json scene;
  json values;
  int budget = 1;          // attempts allowed in this run
  int used = 0;
};

class Manager {
 public:
  Manager(const RunRequest& req, Design d, SolverInfo solver)
      : req_(req), d_(std::move(d)), solver_(std::move(solver)) {}

  int run(Executor* executor);

 private:
  // planning
  std::vector<PlannedCase> plan(int batch, std::uint64_t sobol_offset, std::string& fingerprint, int& generated);
  void dry_run(const std::vector<PlannedCase>& planned);
  // database
  void register_batch(const std::vector<PlannedCase>& planned, int batch, std::uint64_t sobol_offset, int generated,
                      const std::string& fingerprint);
  void recover_stale();
  std::vector<QueuedCase> build_queue();
  void ingest(const Outcome& o);
  // execution
  void run_beds(std::vector<QueuedCase>& queue, Executor& ex);
  void run_cases(std::vector<QueuedCase>& queue, Executor& ex);
  Job case_job(QueuedCase& q);
  void progress(bool final_line);
  void beat(bool only_when_due);
  int threads_per_case(const Executor& ex) const;

  const RunRequest& req_;
  Design d_;
  SolverInfo solver_;
  std::unique_ptr<Db> db_;
  fs::path work_;
  std::int64_t campaign_id_ = 0;
  std::int64_t run_id_ = 0;
  std::map<std::string, std::string> bed_paths_;   // bed id -> bed.h5
  std::map<std::string, std::string> bed_failed_;  // bed id -> reason
  int threads_ = 1;
  int jobs_ = 1;
  std::string slot_memory_;   // LPBF_MAX_MEMORY for each case: the machine's available memory / slots
  // progress
  int total_ = 0, done_ = 0, failed_ = 0, running_ = 0;
  std::vector<double> walls_;
  std::chrono::steady_clock::time_point last_progress_{};
  std::chrono::steady_clock::time_point last_beat_{};
  bool aborted_ = false;
};

std::vector<PlannedCase> Manager::plan(int batch, std::uint64_t sobol_offset, std::string& fingerprint, int& generated) {
  // extend --points FILE alone adds just those points; otherwise the sampler runs again
  // (a new LHS batch, the next Sobol points, or the re-expanded grid/list/oat).
  std::vector<Point> points;
  const bool only_csv = req_.extend && !req_.points.empty() && req_.extend_samples == 0;
  if (!only_csv) points = sample_points(d_, batch, sobol_offset, req_.extend ? req_.extend_samples : 0);
  generated = static_cast<int>(points.size());
  // The solver identity is part of every case id, so a new solver makes a different design.
  std::string fp = d_.text + "\n" + io::canonical_dump(normalized(d_.base_scene)) + "\n" + solver_.identity + "\n";
  if (!d_.points_csv.empty()) fp += sha256_file(d_.points_csv) + "\n";
  std::vector<PlannedCase> planned = plan_cases(d_, points, solver_.identity, d_.file.filename().string());
  for (const auto& csv : req_.points) {
    auto extra = points_from_csv(d_, csv);
    fp += sha256_file(csv) + "\n";
    auto more = plan_cases(d_, extra, solver_.identity, csv.filename().string());
    planned.insert(planned.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  }
  fingerprint = sha256_hex(fp + (req_.extend ? fmt::format("extend {} {}", batch, req_.extend_samples) : ""));
  return planned;
}

void Manager::dry_run(const std::vector<PlannedCase>& planned) {
  std::set<std::string> finished;
  if (!is_new_database(req_.db)) {
    auto db = open_reader(req_.db);
    Stmt s(*db, "SELECT case_id FROM result");
    while (s.step()) finished.insert(s.text(0));
  }
  int fresh = 0, cached = 0, dropped = 0;
  fmt::print("{:>5}  {:<12} {:<9} {}\n", "point", "case", "state", "values");
  for (std::size_t i = 0; i < planned.size(); ++i) {
    const auto& p = planned[i];
    std::string state = p.case_id.empty() ? "dropped" : finished.count(p.case_id) ? "done" : "new";
    (p.case_id.empty() ? dropped : finished.count(p.case_id) ? cached : fresh)++;
    fmt::print("{:>5}  {:<12} {:<9} {}{}\n", i + 1, p.case_id.substr(0, 12), state, p.values.dump(),
               p.dropped_by.empty() ? "" : "  (dropped by " + p.dropped_by + ")");
  }
  fmt::print("campaign '{}': {} points: {} to run, {} already in {}, {} dropped by constraints; solver: {}\n", d_.name,
             planned.size(), fresh, cached, req_.db, dropped, solver_.identity);
}

void Manager::register_batch(const std::vector<PlannedCase>& planned, int batch, std::uint64_t sobol_offset, int generated,
                             const std::string& fingerprint) {
  Transaction tx(*db_);
  Stmt(*db_, "INSERT OR IGNORE INTO campaign(name, description, created_utc) VALUES (?, ?, ?)")
      .bind(1, d_.name).bind(2, d_.description).bind(3, utc_now()).run();
  {
    Stmt s(*db_, "SELECT campaign_id FROM campaign WHERE name = ?");
    s.bind(1, d_.name).step();
    campaign_id_ = s.i64(0);
  }
  Stmt(*db_,
       "INSERT INTO design(campaign_id, batch, design_path, design_toml, base_scene_json, fingerprint, sampler, samples, "
       "sobol_offset, seed, scramble, policy, retries, timeout_s, solver_json, solver_identity, added_utc) "
       "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)")
      .bind(1, campaign_id_).bind(2, batch).bind(3, d_.file.string()).bind(4, d_.text)
      .bind(5, io::canonical_dump(d_.base_scene)).bind(6, fingerprint).bind(7, sampler_name(d_.sampler))
      .bind(8, generated).bind(9, static_cast<std::int64_t>(sobol_offset)).bind(10, static_cast<std::int64_t>(d_.seed))
      .bind(11, d_.scramble ? 1 : 0).bind(12, policy_name(d_.exec.policy)).bind(13, d_.exec.retries)
      .bind(14, d_.exec.timeout_s).bind(15, json(solver_.command).dump()).bind(16, solver_.identity).bind(17, utc_now())
      .run();
  Stmt fac(*db_, "INSERT INTO factor(campaign_id, batch, position, key, levels_json, lower, upper, scale, count) VALUES (?,?,?,?,?,?,?,?,?)");
  for (std::size_t i = 0; i < d_.factors.size(); ++i) {
    const auto& f = d_.factors[i];
    fac.bind(1, campaign_id_).bind(2, batch).bind(3, static_cast<int>(i)).bind(4, f.key);
    if (f.levels.empty()) fac.bind_null(5);
    else fac.bind(5, json(f.levels).dump());
    if (f.has_range) fac.bind(6, f.lo).bind(7, f.hi);
    else fac.bind_null(6).bind_null(7);
    fac.bind(8, f.log_scale ? "log" : "linear");
    if (f.count) fac.bind(9, f.count);
    else fac.bind_null(9);
    fac.run();
  }
  Stmt ins_case(*db_,
                "INSERT OR IGNORE INTO case_(case_id, key_json, solver_identity, bed_id, power_W, speed_m_per_s, spot_diameter_m, "
                "absorptivity, layer_thickness_m, spacing_m, powder_seed, created_utc) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)");
  Stmt ins_point(*db_, "INSERT INTO point(campaign_id, point_index, batch, values_json, case_id, dropped_by) VALUES (?,?,?,?,?,?)");
  const auto next = db_->scalar_int(fmt::format("SELECT coalesce(max(point_index), 0) FROM point WHERE campaign_id = {}", campaign_id_));
  auto num = [](const json& s, const char* t, const char* k) -> std::optional<double> {
    if (!s.contains(t) || !s[t].contains(k) || !s[t][k].is_number()) return std::nullopt;
    return s[t][k].get<double>();
  };
  const auto now = utc_now();
  for (std::size_t i = 0; i < planned.size(); ++i) {
    const auto& p = planned[i];
    if (!p.case_id.empty()) {
      ins_case.bind(1, p.case_id).bind(2, p.key_text).bind(3, solver_.identity);
      if (p.bed_id.empty()) ins_case.bind_null(4);
      else ins_case.bind(4, p.bed_id);
      ins_case.bind(5, num(p.scene, "laser", "power_W")).bind(6, num(p.scene, "laser", "speed_m_per_s"))
          .bind(7, num(p.scene, "laser", "spot_diameter_m")).bind(8, num(p.scene, "material", "absorptivity"))
          .bind(9, num(p.scene, "powder", "layer_thickness_m")).bind(10, num(p.scene, "numerics", "spacing_m"));
      if (p.scene.contains("powder")) ins_case.bind(11, p.scene["powder"]["seed"].get<std::int64_t>());
      else ins_case.bind_null(11);
      ins_case.bind(12, now).run();
    }
    ins_point.bind(1, campaign_id_).bind(2, next + static_cast<std::int64_t>(i) + 1).bind(3, batch).bind(4, p.values.dump());
    if (p.case_id.empty()) ins_point.bind_null(5).bind(6, p.dropped_by);
    else ins_point.bind(5, p.case_id).bind_null(6);
    ins_point.run();
  }
  tx.commit();
}

void Manager::recover_stale() {
  // Attempts left `running` by a manager that died: the lock proves no manager owns them now.
  struct Stale {
    std::int64_t attempt_id;
    std::string case_id, workdir, host;
    pid_t pid;
    unsigned long long ticks;
  };
  std::vector<Stale> stale;
  {
    Stmt s(*db_, "SELECT attempt_id, case_id, workdir, host, coalesce(pid, 0), coalesce(pid_start_ticks, 0) FROM attempt WHERE status = 'running'");
    while (s.step())
      stale.push_back({s.i64(0), s.text(1), s.text(2), s.text(3), static_cast<pid_t>(s.i64(4)), static_cast<unsigned long long>(s.i64(5))});
  }
  const auto me = hostname();
  int ingested = 0, lost = 0;
  for (const auto& a : stale) {
    if (a.host == me && process_alive(a.pid, a.ticks)) {
      // An orphaned solver still running: stop it so its half-written files are not mistaken
      // for a result, and so it does not compete with the rerun.
      ::kill(-a.pid, SIGKILL);
      for (int i = 0; i < 200 && process_alive(a.pid, a.ticks); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    Job j;
    j.id = a.case_id;
    j.attempt_id = a.attempt_id;
    j.workdir = a.workdir;
    Outcome o = classify(j, nullptr);
    if (o.status == "ok" || o.status == "diverged") {
      o.reason = o.status == "ok" ? "finished on disk; ingested after a manager restart" : o.reason;
      ++ingested;
    } else {
      o.status = "lost";
      o.reason = "the manager stopped while this attempt ran; requeued";
      o.artifacts.clear();
      o.summary_text.clear();
      ++lost;
    }
    ingest(o);
  }
  Stmt(*db_, "DELETE FROM bed WHERE status = 'running'").run();
  // Runs that never recorded their end were stopped by a kill or a crash: say so, here and
  // in the database (their last heartbeat is the last time they were known alive).
  std::vector<std::string> dead;
  {
    Stmt s(*db_, "SELECT coalesce(pid, 0), host, heartbeat_utc FROM run WHERE finished_utc IS NULL ORDER BY run_id");
    while (s.step()) dead.push_back(fmt::format("pid {} on {}, last heartbeat {}", s.i64(0), s.text(1), s.text(2)));
  }
  Stmt(*db_, "UPDATE run SET finished_utc = heartbeat_utc, outcome = 'died' WHERE finished_utc IS NULL").run();
  const auto recovered = fmt::format("{} finished case(s) ingested from disk, {} interrupted attempt(s) requeued", ingested, lost);
  if (!dead.empty())
    say("campaign: recovering after {} ({}): {}\n", dead.size() == 1 ? "a dead manager" : "dead managers", fmt::join(dead, "; "), recovered);
  else if (!stale.empty())
    say("campaign: resumed: {}\n", recovered);
}

std::vector<QueuedCase> Manager::build_queue() {
  Stmt s(*db_,
         "SELECT p.case_id, min(p.point_index) AS first, c.key_json, coalesce(c.bed_id, ''), "
         "  EXISTS (SELECT 1 FROM result r WHERE r.case_id = p.case_id), "
         "  (SELECT count(*) FROM attempt a WHERE a.case_id = p.case_id AND a.status IN ('failed','crashed','timeout','nonfinite')), "
         "  (SELECT values_json FROM point q WHERE q.campaign_id = p.campaign_id AND q.case_id = p.case_id ORDER BY point_index LIMIT 1) "
         "FROM point p JOIN case_ c ON c.case_id = p.case_id WHERE p.campaign_id = ? GROUP BY p.case_id ORDER BY first");
  s.bind(1, campaign_id_);
  std::vector<QueuedCase> q;
  total_ = done_ = failed_ = 0;
  const int allowed = 1 + d_.exec.retries;
  while (s.step()) {
    ++total_;
    if (s.i64(4)) {
      ++done_;
      continue;
    }
    const int failures = static_cast<int>(s.i64(5));
    const int budget = req_.retry_failed ? allowed : allowed - failures;
    if (budget <= 0) {
      ++failed_;
      continue;
    }
    QueuedCase c;
    c.case_id = s.text(0);
    c.scene = json::parse(s.text(2)).at("scene");
    c.bed_id = s.text(3);
    c.values = json::parse(s.text(6));
    c.budget = budget;
    q.push_back(std::move(c));
  }
  return q;
}

void Manager::ingest(const Outcome& o) {
  // One transaction per batch of events is opened by the caller; this only writes rows.
  if (o.attempt_id == 0) {  // a bed
    Stmt s(*db_,
           "UPDATE bed SET status = ?, reason = ?, path = ?, bytes = ?, sha256 = ?, stdout_json = ?, exit_code = ?, term_signal = ?, "
           "wall_s = ?, stderr_tail = ?, finished_utc = ? WHERE bed_id = ?");
    s.bind(1, o.status).bind(2, o.reason);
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
    return;
  }
  Stmt up(*db_,
          "UPDATE attempt SET status = ?, reason = ?, exit_code = ?, term_signal = ?, wall_s = ?, cpu_user_s = ?, cpu_sys_s = ?, "
          "max_rss_kB = ?, stderr_tail = ?, finished_utc = ?, host = ?, worker = ?, pid = coalesce(nullif(?, 0), pid), "
          "pid_start_ticks = coalesce(nullif(?, 0), pid_start_ticks) WHERE attempt_id = ?");
  up.bind(1, o.status).bind(2, o.reason);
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
  if (o.status != "ok" && o.status != "diverged") return;
  const json s = json::parse(o.summary_text);
  std::string cols = "case_id, attempt_id, status", marks = "?, ?, ?";
  for (const auto& c : summary_columns()) cols += std::string(", ") + c.column, marks += ", ?";
  Stmt ins(*db_, fmt::format("INSERT INTO result({}, summary_json) VALUES ({}, ?) ON CONFLICT(case_id) DO NOTHING", cols, marks));
  ins.bind(1, o.id).bind(2, o.attempt_id).bind(3, o.status);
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

int Manager::threads_per_case(const Executor& ex) const {
  if (d_.exec.threads_per_case > 0) return d_.exec.threads_per_case;
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int per_node = ex.ranks() > 1 ? mpi_local_size() : ex.slots();
  return std::max(1, cores / std::max(1, per_node));
}

Job Manager::case_job(QueuedCase& q) {
  // Attempt numbers continue across runs; each attempt gets a fresh directory, so an orphan of a
  // killed manager can never write into the directory of the attempt that replaces it.
  const auto no = db_->scalar_int(fmt::format("SELECT coalesce(max(attempt_no), 0) + 1 FROM attempt WHERE case_id = '{}'", q.case_id));
  const fs::path dir = work_ / "cases" / q.case_id.substr(0, 2) / q.case_id / fmt::format("a{}", no);
  fs::create_directories(dir);
  write_file(dir / "scene.toml", scene_to_toml(q.scene));
  write_file(dir / "params.json", q.values.dump(2) + "\n");
  Job j;
  j.kind = Job::Kind::Case;
  j.id = q.case_id;
  j.argv = solver_.command;
  for (const auto& a : {std::string("solve"), (dir / "scene.toml").string(), std::string("--out"), dir.string()}) j.argv.push_back(a);
  if (!q.bed_id.empty()) {
    // The case id was computed on the scene as designed; the cached bed is substituted here.
    // bed_file first: setting method = "file" re-validates and needs the file named.
    j.argv.insert(j.argv.end(), {"--set", "powder.bed_file=" + bed_paths_.at(q.bed_id), "--set", "powder.method=file"});
  }
  j.env = {{"OMP_NUM_THREADS", std::to_string(threads_)}, {"LPBF_CASE_ID", q.case_id}};
  if (!slot_memory_.empty()) j.env.emplace_back("LPBF_MAX_MEMORY", slot_memory_);
  j.workdir = dir.string();
  j.timeout_s = d_.exec.timeout_s;
  const auto scene_sha = sha256_hex(io::canonical_dump(normalized(q.scene)));
  Stmt s(*db_,
         "INSERT INTO attempt(case_id, attempt_no, campaign_id, status, workdir, host, worker, threads, started_utc, "
         "solver_command_json, solver_version, solver_binary_sha256, scene_sha256, seed, engine_version) "
         "VALUES (?,?,?,'running',?,?,0,?,?,?,?,?,?,?,?)");
  s.bind(1, q.case_id).bind(2, no).bind(3, campaign_id_).bind(4, j.workdir).bind(5, hostname()).bind(6, threads_)
      .bind(7, utc_now()).bind(8, json(j.argv).dump()).bind(9, solver_.identity).bind(10, solver_.binary_sha256).bind(11, scene_sha);
  if (q.scene.contains("powder")) s.bind(12, q.scene["powder"]["seed"].get<std::int64_t>());
  else s.bind_null(12);
  s.bind(13, fmt::format("lpbf {} ({})", kVersion, kGitDescribe)).run();
  j.attempt_id = db_->last_insert_id();
  return j;
}

void Manager::progress(bool final_line) {
  if (req_.quiet) return;
  const auto now = std::chrono::steady_clock::now();
  const bool tty = ::isatty(2);
  if (!final_line && now - last_progress_ < std::chrono::milliseconds(tty ? 200 : 10000)) return;
  last_progress_ = now;
  const int remaining = total_ - done_ - failed_;
  double eta = NAN;
  if (!walls_.empty()) {
    auto w = walls_;
    std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2), w.end());
    eta = w[w.size() / 2] * std::ceil(static_cast<double>(remaining) / std::max(1, jobs_));
  }
  const auto line = fmt::format("[{}] {}/{} done, {} failed, {} running, ETA {}", d_.name, done_, total_, failed_, running_,
                                remaining == 0 ? "0s" : duration_text(eta));
  if (tty) say("\r{:<78}{}", line, final_line ? "\n" : "");
  else say("{}\n", line);
}

void Manager::beat(bool only_when_due) {
  // Cases and beds longer than status's liveness limit must not make a working manager look dead.
  const auto now = std::chrono::steady_clock::now();
  if (only_when_due && now - last_beat_ < std::chrono::duration<double>(kHeartbeatInterval_s)) return;
  Stmt(*db_, "UPDATE run SET heartbeat_utc = ? WHERE run_id = ?").bind(1, utc_now()).bind(2, run_id_).run();
  last_beat_ = now;
}

void Manager::run_beds(std::vector<QueuedCase>& queue, Executor& ex) {
  std::map<std::string, const QueuedCase*> need;
  for (const auto& q : queue) {
    if (q.bed_id.empty() || need.count(q.bed_id)) continue;
    Stmt s(*db_, "SELECT path, sha256 FROM bed WHERE bed_id = ? AND status = 'ok'");
    s.bind(1, q.bed_id);
    if (s.step() && fs::is_regular_file(s.text(0)) && sha256_file(s.text(0)) == s.text(1)) {
      bed_paths_[q.bed_id] = s.text(0);
      continue;
    }
    need[q.bed_id] = &q;
  }
  if (need.empty()) return;
  std::deque<Job> jobs;
  {
    Transaction tx(*db_);
    for (const auto& [id, q] : need) {
      const fs::path dir = work_ / "beds" / id;
      fs::create_directories(dir);
      write_file(dir / "scene.toml", scene_to_toml(q->scene));
      Job j;
      j.kind = Job::Kind::Bed;
      j.id = id;
      j.argv = solver_.command;
      for (const auto& a : {std::string("bed"), (dir / "scene.toml").string(), std::string("--out"), (dir / "bed.h5").string()})
        j.argv.push_back(a);
      j.env = {{"OMP_NUM_THREADS", std::to_string(threads_)}};
      j.workdir = dir.string();
      j.timeout_s = d_.exec.timeout_s;
      Stmt(*db_, "INSERT OR REPLACE INTO bed(bed_id, inputs_json, status, workdir, host, started_utc) VALUES (?,?,'running',?,?,?)")
          .bind(1, id).bind(2, io::canonical_dump(bed_inputs(q->scene))).bind(3, j.workdir).bind(4, hostname()).bind(5, utc_now()).run();
      jobs.push_back(std::move(j));
    }
    tx.commit();
  }
  if (!req_.quiet) say("[{}] building {} powder bed(s) (each serves every laser setting on it)\n", d_.name, jobs.size());
  std::vector<Started> started;
  std::vector<Outcome> finished;
  while (!jobs.empty() || ex.busy() > 0) {
    while (!jobs.empty() && ex.busy() < ex.slots() && !g_stop_signal) {
      ex.submit(jobs.front());
      jobs.pop_front();
    }
    if (g_stop_signal) {
      ex.cancel_all();
      jobs.clear();
    }
    started.clear();
    finished.clear();
    ex.wait_events(0.5, started, finished);
    if (finished.empty()) {
      beat(true);
      continue;
    }
    Transaction tx(*db_);
    for (auto& o : finished) {
      o.attempt_id = 0;
      ingest(o);
      if (o.status == "ok") {
        for (const auto& a : o.artifacts)
          if (a.kind == "bed.h5") bed_paths_[o.id] = a.path;
      } else {
        bed_failed_[o.id] = o.reason;
      }
    }
    beat(false);
    tx.commit();
  }
}

void Manager::run_cases(std::vector<QueuedCase>& queue, Executor& ex) {
  std::deque<QueuedCase*> pending;
  for (auto& q : queue) pending.push_back(&q);
  std::map<std::int64_t, QueuedCase*> in_flight;
  std::vector<Started> started;
  std::vector<Outcome> finished;
  bool stop = false;
  while ((!stop && !pending.empty()) || ex.busy() > 0) {
    if (g_stop_signal && !stop) {
      stop = true;
      ex.cancel_all();
    }
    if (!stop && !pending.empty() && ex.busy() < ex.slots()) {
      std::vector<Job> batch;
      std::vector<Outcome> bed_failures;
      {
        // Attempt rows are committed before their process exists: a child is never untracked.
        Transaction tx(*db_);
        while (!pending.empty() && ex.busy() + static_cast<int>(batch.size()) < ex.slots()) {
          QueuedCase* q = pending.front();
          pending.pop_front();
          if (!q->bed_id.empty() && !bed_paths_.count(q->bed_id)) {
            Outcome o;
            o.id = q->case_id;
            o.status = "failed";
            o.reason = fmt::format("powder bed {} could not be built: {}", q->bed_id.substr(0, 12),
                                   bed_failed_.count(q->bed_id) ? bed_failed_[q->bed_id] : "not built");
            o.host = hostname();
            bed_failures.push_back(std::move(o));
            q->used = q->budget;  // a bed failure is not retried within this run
            // Record an attempt row so the failure is visible, never a silent gap.
            const auto no = db_->scalar_int(fmt::format("SELECT coalesce(max(attempt_no), 0) + 1 FROM attempt WHERE case_id = '{}'", q->case_id));
            Stmt(*db_,
                 "INSERT INTO attempt(case_id, attempt_no, campaign_id, status, reason, workdir, host, worker, threads, started_utc, "
                 "finished_utc, solver_command_json, solver_version, solver_binary_sha256, scene_sha256, engine_version) "
                 "VALUES (?,?,?,'failed',?,?,?,0,0,?,?,?,?,?,?,?)")
                .bind(1, q->case_id).bind(2, no).bind(3, campaign_id_).bind(4, bed_failures.back().reason)
                .bind(5, (work_ / "beds" / q->bed_id).string()).bind(6, hostname()).bind(7, utc_now()).bind(8, utc_now())
                .bind(9, json(solver_.command).dump()).bind(10, solver_.identity).bind(11, solver_.binary_sha256)
                .bind(12, sha256_hex(io::canonical_dump(normalized(q->scene)))).bind(13, fmt::format("lpbf {} ({})", kVersion, kGitDescribe))
                .run();
            ++failed_;
            continue;
          }
          batch.push_back(case_job(*q));
          in_flight[batch.back().attempt_id] = q;
        }
        tx.commit();
      }
      for (const auto& j : batch) {
        ex.submit(j);
        ++running_;
      }
      if (!bed_failures.empty() && d_.exec.policy == FailurePolicy::Abort) stop = aborted_ = true;
    }
    started.clear();
    finished.clear();
    ex.wait_events(0.5, started, finished);
    if (!started.empty() || !finished.empty()) {
      Transaction tx(*db_);
      Stmt pid(*db_, "UPDATE attempt SET pid = ?, pid_start_ticks = ?, host = ?, worker = ? WHERE attempt_id = ? AND status = 'running'");
      for (const auto& s : started)
        pid.bind(1, static_cast<std::int64_t>(s.pid)).bind(2, static_cast<std::int64_t>(s.pid_start_ticks)).bind(3, s.host)
            .bind(4, s.worker).bind(5, s.attempt_id).run();
      for (auto& o : finished) {
        if (stop && g_stop_signal && o.status != "ok" && o.status != "diverged") {
          o.status = "cancelled";
          o.reason = fmt::format("interrupted by signal {}; requeued on the next run", static_cast<int>(g_stop_signal));
        }
        ingest(o);
      }
      beat(false);
      tx.commit();
      for (const auto& o : finished) {
        QueuedCase* q = in_flight.at(o.attempt_id);
        in_flight.erase(o.attempt_id);
        --running_;
        ++q->used;
        if (o.status == "ok" || o.status == "diverged") {
          ++done_;
          if (o.have_exit) walls_.push_back(o.exit.wall_s);
        } else if (o.status == "cancelled") {
        } else if (q->used < q->budget && !stop) {
          pending.push_back(q);  // retry later, after the cases not yet tried
        } else {
          ++failed_;
          if (d_.exec.policy == FailurePolicy::Abort) {
            stop = aborted_ = true;
            if (!req_.quiet)
              say("\n[{}] on_failure = \"abort\": case {} {} ({}); stopping after the running cases\n", d_.name,
                  o.id.substr(0, 12), o.status, o.reason);
          }
        }
      }
    } else {
      beat(true);
    }
    progress(false);
  }
  progress(true);
}

int Manager::run(Executor* given) {
  // Taken before anything is read for planning, so what this run decides from the database
  // stays true until it ends. A dry run writes nothing and takes no lock.
  std::optional<WriterLock> lock;
  if (!req_.dry_run) lock.emplace(req_.db);
  // Prints to a closed pipe fail with EPIPE instead of killing the manager mid-campaign.
  std::optional<ScopedSignal> no_sigpipe;
  if (!req_.dry_run) no_sigpipe.emplace(SIGPIPE, SIG_IGN);
  // Design and points are fully expanded and validated before the database is touched.
  const bool exists = !is_new_database(req_.db);
  int batch = 0;
  std::uint64_t sobol_offset = 0;
  std::string fingerprint;
  int generated = 0;
  if (req_.extend) {
    if (!exists)
      throw Error(fmt::format("{}: {}; `campaign extend` adds to an existing campaign (use `campaign run`)", req_.db,
                              fs::exists(req_.db) ? "no campaign has run into it" : "no such database"));
    auto rd = open_reader(req_.db);
    Stmt s(*rd,
           "SELECT count(*), coalesce(max(d.batch), -1), coalesce(sum(CASE WHEN d.sampler = 'sobol' THEN d.samples ELSE 0 END), 0) "
           "FROM design d JOIN campaign c ON c.campaign_id = d.campaign_id WHERE c.name = ?");
    s.bind(1, d_.name).step();
    if (s.i64(0) == 0) throw Error(fmt::format("{}: no campaign named '{}' to extend (run it first)", req_.db, d_.name));
    batch = static_cast<int>(s.i64(1)) + 1;
    sobol_offset = static_cast<std::uint64_t>(s.i64(2));
    if ((d_.sampler == Sampler::Lhs || d_.sampler == Sampler::Sobol) && req_.extend_samples == 0 && req_.points.empty())
      throw Error(fmt::format("campaign extend of a {} design needs --samples N (or --points FILE.csv)", sampler_name(d_.sampler)));
  }
  auto planned = plan(batch, sobol_offset, fingerprint, generated);
  if (req_.dry_run) {
    dry_run(planned);
    return 0;
  }

  bool new_batch = true;
  if (exists && !req_.extend) {
    auto rd = open_reader(req_.db);
    Stmt s(*rd, "SELECT d.fingerprint FROM design d JOIN campaign c ON c.campaign_id = d.campaign_id WHERE c.name = ?");
    s.bind(1, d_.name);
    bool any = false;
    while (s.step()) {
      any = true;
      new_batch &= s.text(0) != fingerprint;
    }
    if (any && new_batch)
      throw Error(fmt::format("{}: campaign '{}' exists with a different design, base scene or solver version; nothing was changed. "
                              "Use `lpbf campaign extend {} --db {}` to add the new points, or give the campaign a new name",
                              req_.db, d_.name, req_.design_file.string(), req_.db));
  }
  if (req_.extend) {
    // Points already in the campaign (same case id) are not added again.
    auto rd = open_reader(req_.db);
    std::set<std::string> have;
    Stmt s(*rd, "SELECT p.case_id FROM point p JOIN campaign c ON c.campaign_id = p.campaign_id WHERE c.name = ? AND p.case_id IS NOT NULL");
    s.bind(1, d_.name);
    while (s.step()) have.insert(s.text(0));
    std::erase_if(planned, [&](const PlannedCase& p) { return !p.case_id.empty() && have.count(p.case_id); });
    if (planned.empty()) throw Error(fmt::format("campaign extend: every point of {} is already in campaign '{}'", req_.design_file.string(), d_.name));
  }

  work_ = fs::absolute(req_.work_dir.empty() ? sidecar_dir(req_.db, ".cases") : req_.work_dir).lexically_normal();
  fs::create_directories(work_);
  db_ = open_writer(req_.db);
  if (new_batch) register_batch(planned, batch, sobol_offset, generated, fingerprint);
  else {
    Stmt s(*db_, "SELECT campaign_id FROM campaign WHERE name = ?");
    s.bind(1, d_.name).step();
    campaign_id_ = s.i64(0);
  }

  std::unique_ptr<Executor> local;
  jobs_ = req_.jobs > 0 ? req_.jobs : d_.exec.jobs > 0 ? d_.exec.jobs : 1;
  Executor* ex = given;
  if (!ex) {
    local = make_local_executor(jobs_);
    ex = local.get();
  }
  jobs_ = ex->slots();
  threads_ = threads_per_case(*ex);
  // Cases running side by side share the memory: each is refused up front if its estimate
  // exceeds its share (MPI workers on other hosts check their own machine instead).
  if (ex->ranks() <= 1)
    if (const auto avail = core::available_memory_bytes()) slot_memory_ = std::to_string(*avail / std::size_t(jobs_));
  {
    Transaction tx(*db_);
    recover_stale();
    Stmt(*db_, "INSERT INTO run(campaign_id, host, pid, jobs, mpi_ranks, started_utc, heartbeat_utc) VALUES (?,?,?,?,?,?,?)")
        .bind(1, campaign_id_).bind(2, hostname()).bind(3, static_cast<std::int64_t>(::getpid())).bind(4, jobs_)
        .bind(5, ex->ranks()).bind(6, utc_now()).bind(7, utc_now()).run();
    run_id_ = db_->last_insert_id();
    tx.commit();
  }

  g_stop_signal = 0;
  std::optional<ScopedSignal> on_int(std::in_place, SIGINT, on_stop_signal), on_term(std::in_place, SIGTERM, on_stop_signal);

  auto queue = build_queue();
  if (!req_.quiet)
    say("[{}] {} cases ({} done before, {} to run) on {} {} x {} thread(s); solver {}\n", d_.name, total_, done_,
        queue.size(), jobs_, ex->ranks() > 1 ? "MPI worker(s)" : "slot(s)", threads_, solver_.identity);
  run_beds(queue, *ex);
  run_cases(queue, *ex);

  on_int.reset();
  on_term.reset();
  const int code = g_stop_signal ? 130 : (aborted_ || failed_ > 0) ? 1 : 0;
  {
    Transaction tx(*db_);
    Stmt(*db_, "UPDATE run SET finished_utc = ?, heartbeat_utc = ?, outcome = ? WHERE run_id = ?")
        .bind(1, utc_now()).bind(2, utc_now())
        .bind(3, g_stop_signal ? "interrupted" : aborted_ ? "aborted" : failed_ > 0 ? "failures" : "complete").bind(4, run_id_).run();
    tx.commit();
  }
  db_->exec("PRAGMA wal_checkpoint(TRUNCATE)");
  if (!req_.quiet)
    say("[{}] {} of {} cases finished, {} failed{} -> {}\n", d_.name, done_, total_, failed_,
        failed_ ? fmt::format(" (lpbf campaign status --db {})", req_.db) : "", req_.db);
  return code;
}

}  // namespace

SolverInfo resolve_solver(const Design& d) {
  SolverInfo s;
  if (const char* env = std::getenv("LPBF_SOLVER"); env && *env) {
    std::stringstream ss(env);
    std::string w;
    while (ss >> w) s.command.push_back(w);
  } else if (!d.exec.solver.empty()) {
    s.command = d.exec.solver;
  } else {
    s.command = {fs::read_symlink("/proc/self/exe").string()};
  }
  s.program = find_program(s.command.at(0));
  if (s.program.empty())
    throw Error(fmt::format("solver '{}' not found or not executable (set [execution] solver or LPBF_SOLVER)", s.command[0]));
  auto version = s.command;
  version.push_back("--version");
  try {
    const auto out = capture_output(version);
    s.identity = trim(out.substr(0, out.find('\n')));
  } catch (const Error& e) {
    throw Error(fmt::format("cannot identify the solver: {}", e.what()));
  }
  if (s.identity.empty()) throw Error(fmt::format("solver '{}' printed no --version line", s.program));
  s.binary_sha256 = sha256_file(s.program);
  return s;
}

int run_campaign(const RunRequest& req, Executor* executor) {
  Design d = load_design(req.design_file);
  for (const auto& p : req.points) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
      throw Error(fmt::format("{}: points file not found{}", p.string(), ec ? " (" + ec.message() + ")" : std::string{}));
  }
  SolverInfo solver = resolve_solver(d);
  Manager m(req, std::move(d), std::move(solver));
  return m.run(executor);
}

int campaign_run_main(const RunRequest& req) {
  if (!mpi_launched() || mpi_size() == 1) return run_campaign(req, nullptr);
  if (mpi_rank() > 0) {
    if (!req.dry_run) mpi_worker_loop();
    return 0;
  }
  if (req.dry_run) return run_campaign(req, nullptr);
  auto ex = make_mpi_executor();  // its destructor stops the workers on every path
  return run_campaign(req, ex.get());
}

}  // namespace lpbf::campaign
