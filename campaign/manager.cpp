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
#include "campaign/store/campaign_store.hpp"
#include "campaign/store/database.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/writer_lock.hpp"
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

// What a run would register: the planned cases of its batch and the batch's identity.
struct RunPlan {
  std::vector<PlannedCase> cases;
  int batch = 0;
  std::uint64_t sobol_offset = 0;
  int generated = 0;
  std::string fingerprint;
  bool new_batch = true;
};

std::string design_label(const Design& d, const RunOptions& o) {
  return o.design_label.empty() ? d.file.string() : o.design_label;
}

// The points of this run's batch, planned; `rd` (null: no database yet) gives an extension's
// batch number and Sobol offset. Reads only.
RunPlan plan_points(const Design& d, const std::vector<PointBatch>& extra, const RunOptions& o, ResultsReader* rd) {
  RunPlan p;
  if (o.extend) {
    const BatchSummary b = rd ? rd->batches(d.name) : BatchSummary{};
    if (b.batches == 0) throw Error(fmt::format("{}: no campaign named '{}' to extend (run it first)", o.db_label, d.name));
    p.batch = b.last_batch + 1;
    p.sobol_offset = b.sobol_samples;
    if ((d.sampler == Sampler::Lhs || d.sampler == Sampler::Sobol) && o.extend_samples == 0 && extra.empty())
      throw Error(fmt::format("campaign extend of a {} design needs --samples N (or --points FILE.csv)", sampler_name(d.sampler)));
  }
  // extend --points FILE alone adds just those points; otherwise the sampler runs again
  // (a new LHS batch, the next Sobol points, or the re-expanded grid/list/oat).
  std::vector<Point> points;
  const bool only_extra = o.extend && !extra.empty() && o.extend_samples == 0;
  if (!only_extra) points = sample_points(d, p.batch, p.sobol_offset, o.extend ? o.extend_samples : 0);
  p.generated = static_cast<int>(points.size());
  // The solver identity is part of every case id, so a new solver makes a different design.
  std::string fp = d.text + "\n" + io::canonical_dump(normalized(d.base_scene)) + "\n" + o.solver.identity + "\n";
  if (!d.points_csv.empty()) fp += sha256_file(d.points_csv) + "\n";
  p.cases = plan_cases(d, points, o.solver.identity, d.file.filename().string());
  for (const auto& b : extra) {
    fp += b.digest + "\n";
    auto more = plan_cases(d, b.points, o.solver.identity, b.origin);
    p.cases.insert(p.cases.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  }
  p.fingerprint = sha256_hex(fp + (o.extend ? fmt::format("extend {} {}", p.batch, o.extend_samples) : ""));
  return p;
}

// Holds the plan against the campaign the database has: the same design (a rerun resumes it)
// or none; an extension drops the points already in it. Throws before anything is written.
void check_against_database(const Design& d, RunPlan& p, const RunOptions& o, ResultsReader* rd) {
  if (!rd) return;
  if (!o.extend) {
    const auto known = rd->fingerprints(d.name);
    p.new_batch = std::find(known.begin(), known.end(), p.fingerprint) == known.end();
    if (!known.empty() && p.new_batch)
      throw Error(fmt::format("{}: campaign '{}' exists with a different design, base scene or solver version; nothing was changed. "
                              "Use `lpbf campaign extend {} --db {}` to add the new points, or give the campaign a new name",
                              o.db_label, d.name, design_label(d, o), o.db_label));
    return;
  }
  // Points already in the campaign (same case id) are not added again.
  const auto have = rd->case_ids(d.name);
  std::erase_if(p.cases, [&](const PlannedCase& c) { return !c.case_id.empty() && have.count(c.case_id); });
  if (p.cases.empty())
    throw Error(fmt::format("campaign extend: every point of {} is already in campaign '{}'", design_label(d, o), d.name));
}

void print_dry_run(const Design& d, const RunPlan& plan, const RunOptions& o, ResultsReader* rd) {
  const std::set<std::string> finished = rd ? rd->finished_case_ids() : std::set<std::string>{};
  int fresh = 0, cached = 0, dropped = 0;
  fmt::print("{:>5}  {:<12} {:<9} {}\n", "point", "case", "state", "values");
  for (std::size_t i = 0; i < plan.cases.size(); ++i) {
    const auto& p = plan.cases[i];
    std::string state = p.case_id.empty() ? "dropped" : finished.count(p.case_id) ? "done" : "new";
    (p.case_id.empty() ? dropped : finished.count(p.case_id) ? cached : fresh)++;
    fmt::print("{:>5}  {:<12} {:<9} {}{}\n", i + 1, p.case_id.substr(0, 12), state, p.values.dump(),
               p.dropped_by.empty() ? "" : "  (dropped by " + p.dropped_by + ")");
  }
  fmt::print("campaign '{}': {} points: {} to run, {} already in {}, {} dropped by constraints; solver: {}\n", d.name,
             plan.cases.size(), fresh, cached, o.db_label, dropped, o.solver.identity);
}

class Manager {
 public:
  Manager(const Design& d, const RunOptions& o, CampaignStore& store) : d_(d), o_(o), store_(store) {}

  int run(const RunPlan& plan, Executor& ex);

 private:
  void recover_stale();
  std::vector<QueuedCase> build_queue();
  void ingest(const Outcome& o);
  void run_beds(std::vector<QueuedCase>& queue, Executor& ex);
  void run_cases(std::vector<QueuedCase>& queue, Executor& ex);
  Outcome record_bed_failure(QueuedCase& q);
  Job case_job(QueuedCase& q);
  void progress(bool final_line);
  void beat(bool only_when_due);
  int threads_per_case(const Executor& ex) const;

  const Design& d_;
  const RunOptions& o_;
  CampaignStore& store_;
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

void Manager::recover_stale() {
  // Attempts left `running` by a manager that died: the lock proves no manager owns them now.
  const auto stale = store_.running_attempts();
  const auto me = hostname();
  int ingested = 0, lost = 0;
  for (const auto& a : stale) {
    if (a.host == me && process_alive(a.pid, a.pid_start_ticks)) {
      // An orphaned solver still running: stop it so its half-written files are not mistaken
      // for a result, and so it does not compete with the rerun.
      ::kill(-a.pid, SIGKILL);
      for (int i = 0; i < 200 && process_alive(a.pid, a.pid_start_ticks); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    Job j;
    j.id = a.case_id;
    j.attempt_id = a.attempt_id;
    j.workdir = a.workdir;
    Outcome o = classify(j, nullptr);
    if (has_result(o.status)) {
      o.reason = o.status == AttemptStatus::Ok ? "finished on disk; ingested after a manager restart" : o.reason;
      ++ingested;
    } else {
      o.status = AttemptStatus::Lost;
      o.reason = "the manager stopped while this attempt ran; requeued";
      o.artifacts.clear();
      o.summary_text.clear();
      ++lost;
    }
    ingest(o);
  }
  store_.forget_running_beds();
  // Runs that never recorded their end were stopped by a kill or a crash: say so, here and
  // in the database (their last heartbeat is the last time they were known alive).
  const auto dead = store_.close_dead_runs();
  const auto recovered = fmt::format("{} finished case(s) ingested from disk, {} interrupted attempt(s) requeued", ingested, lost);
  if (!dead.empty())
    say("campaign: recovering after {} ({}): {}\n", dead.size() == 1 ? "a dead manager" : "dead managers", fmt::join(dead, "; "), recovered);
  else if (!stale.empty())
    say("campaign: resumed: {}\n", recovered);
}

std::vector<QueuedCase> Manager::build_queue() {
  std::vector<QueuedCase> q;
  total_ = done_ = failed_ = 0;
  const int allowed = 1 + d_.exec.retries;
  for (auto& e : store_.queue(campaign_id_)) {
    ++total_;
    if (e.finished) {
      ++done_;
      continue;
    }
    const int budget = o_.retry_failed ? allowed : allowed - e.failures;
    if (budget <= 0) {
      ++failed_;
      continue;
    }
    QueuedCase c;
    c.case_id = std::move(e.case_id);
    c.scene = std::move(e.scene);
    c.bed_id = std::move(e.bed_id);
    c.values = std::move(e.values);
    c.budget = budget;
    q.push_back(std::move(c));
  }
  return q;
}

void Manager::ingest(const Outcome& o) {
  // One transaction per batch of events is opened by the caller; this only writes rows.
  if (o.attempt_id == 0) store_.record_bed(o);
  else store_.record_attempt(o);
}

int Manager::threads_per_case(const Executor& ex) const {
  if (d_.exec.threads_per_case > 0) return d_.exec.threads_per_case;
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  const int per_node = ex.ranks() > 1 ? mpi_local_size() : ex.slots();
  return std::max(1, cores / std::max(1, per_node));
}

AttemptStart attempt_start(const QueuedCase& q, std::int64_t campaign_id, const SolverInfo& solver) {
  AttemptStart a;
  a.case_id = q.case_id;
  a.campaign_id = campaign_id;
  a.host = hostname();
  a.command = solver.command;
  a.solver_version = solver.identity;
  a.solver_binary_sha256 = solver.binary_sha256;
  a.scene_sha256 = sha256_hex(io::canonical_dump(normalized(q.scene)));
  return a;
}

Outcome Manager::record_bed_failure(QueuedCase& q) {
  Outcome o;
  o.id = q.case_id;
  o.status = AttemptStatus::Failed;
  o.reason = fmt::format("powder bed {} could not be built: {}", q.bed_id.substr(0, 12),
                         bed_failed_.count(q.bed_id) ? bed_failed_[q.bed_id] : "not built");
  o.host = hostname();
  // An attempt row makes the failure visible, never a silent gap.
  AttemptStart a = attempt_start(q, campaign_id_, o_.solver);
  a.attempt_no = store_.next_attempt_no(q.case_id);
  a.status = AttemptStatus::Failed;
  a.reason = o.reason;
  a.workdir = (work_ / "beds" / q.bed_id).string();
  store_.begin_attempt(a);
  return o;
}

Job Manager::case_job(QueuedCase& q) {
  // Attempt numbers continue across runs; each attempt gets a fresh directory, so an orphan of a
  // killed manager can never write into the directory of the attempt that replaces it.
  AttemptStart a = attempt_start(q, campaign_id_, o_.solver);
  a.attempt_no = store_.next_attempt_no(q.case_id);
  const fs::path dir = work_ / "cases" / q.case_id.substr(0, 2) / q.case_id / fmt::format("a{}", a.attempt_no);
  fs::create_directories(dir);
  write_file(dir / "scene.toml", scene_to_toml(q.scene));
  write_file(dir / "params.json", q.values.dump(2) + "\n");
  Job j;
  j.kind = Job::Kind::Case;
  j.id = q.case_id;
  j.argv = o_.solver.command;
  for (const auto& arg : {std::string("solve"), (dir / "scene.toml").string(), std::string("--out"), dir.string()}) j.argv.push_back(arg);
  if (!q.bed_id.empty()) {
    // The case id was computed on the scene as designed; the cached bed is substituted here.
    // bed_file first: setting method = "file" re-validates and needs the file named.
    j.argv.insert(j.argv.end(), {"--set", "powder.bed_file=" + bed_paths_.at(q.bed_id), "--set", "powder.method=file"});
  }
  j.env = {{"OMP_NUM_THREADS", std::to_string(threads_)}, {"LPBF_CASE_ID", q.case_id}};
  if (!slot_memory_.empty()) j.env.emplace_back("LPBF_MAX_MEMORY", slot_memory_);
  j.workdir = dir.string();
  j.timeout_s = d_.exec.timeout_s;
  a.workdir = j.workdir;
  a.threads = threads_;
  a.command = j.argv;
  if (q.scene.contains("powder")) a.seed = q.scene["powder"]["seed"].get<std::int64_t>();
  j.attempt_id = store_.begin_attempt(a);
  return j;
}

void Manager::progress(bool final_line) {
  if (o_.quiet) return;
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
  store_.heartbeat(run_id_);
  last_beat_ = now;
}

void Manager::run_beds(std::vector<QueuedCase>& queue, Executor& ex) {
  std::map<std::string, const QueuedCase*> need;
  for (const auto& q : queue) {
    if (q.bed_id.empty() || need.count(q.bed_id)) continue;
    const auto built = store_.built_bed(q.bed_id);
    if (built && fs::is_regular_file(built->first) && sha256_file(built->first) == built->second) {
      bed_paths_[q.bed_id] = built->first;
      continue;
    }
    need[q.bed_id] = &q;
  }
  if (need.empty()) return;
  std::deque<Job> jobs;
  {
    auto tx = store_.transaction();
    for (const auto& [id, q] : need) {
      const fs::path dir = work_ / "beds" / id;
      fs::create_directories(dir);
      write_file(dir / "scene.toml", scene_to_toml(q->scene));
      Job j;
      j.kind = Job::Kind::Bed;
      j.id = id;
      j.argv = o_.solver.command;
      for (const auto& a : {std::string("bed"), (dir / "scene.toml").string(), std::string("--out"), (dir / "bed.h5").string()})
        j.argv.push_back(a);
      j.env = {{"OMP_NUM_THREADS", std::to_string(threads_)}};
      j.workdir = dir.string();
      j.timeout_s = d_.exec.timeout_s;
      store_.begin_bed(id, io::canonical_dump(bed_inputs(q->scene)), j.workdir);
      jobs.push_back(std::move(j));
    }
    tx.commit();
  }
  if (!o_.quiet) say("[{}] building {} powder bed(s) (each serves every laser setting on it)\n", d_.name, jobs.size());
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
    auto tx = store_.transaction();
    for (auto& o : finished) {
      o.attempt_id = 0;
      ingest(o);
      if (o.status == AttemptStatus::Ok) {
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
      bool bed_failures = false;
      {
        // Attempt rows are committed before their process exists: a child is never untracked.
        auto tx = store_.transaction();
        while (!pending.empty() && ex.busy() + static_cast<int>(batch.size()) < ex.slots()) {
          QueuedCase* q = pending.front();
          pending.pop_front();
          if (!q->bed_id.empty() && !bed_paths_.count(q->bed_id)) {
            record_bed_failure(*q);
            bed_failures = true;
            q->used = q->budget;  // a bed failure is not retried within this run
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
      if (bed_failures && d_.exec.policy == FailurePolicy::Abort) stop = aborted_ = true;
    }
    started.clear();
    finished.clear();
    ex.wait_events(0.5, started, finished);
    if (!started.empty() || !finished.empty()) {
      auto tx = store_.transaction();
      for (const auto& s : started) store_.record_started(s);
      for (auto& o : finished) {
        if (stop && g_stop_signal && !has_result(o.status)) {
          o.status = AttemptStatus::Cancelled;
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
        if (has_result(o.status)) {
          ++done_;
          if (o.have_exit) walls_.push_back(o.exit.wall_s);
        } else if (o.status == AttemptStatus::Cancelled) {
        } else if (q->used < q->budget && !stop) {
          pending.push_back(q);  // retry later, after the cases not yet tried
        } else {
          ++failed_;
          if (d_.exec.policy == FailurePolicy::Abort) {
            stop = aborted_ = true;
            if (!o_.quiet)
              say("\n[{}] on_failure = \"abort\": case {} {} ({}); stopping after the running cases\n", d_.name,
                  o.id.substr(0, 12), to_string(o.status), o.reason);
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

int Manager::run(const RunPlan& plan, Executor& ex) {
  work_ = fs::absolute(o_.work_dir).lexically_normal();
  fs::create_directories(work_);
  if (plan.new_batch) {
    auto tx = store_.transaction();
    BatchRecord b;
    b.design = &d_;
    b.batch = plan.batch;
    b.design_path = d_.file.string();
    b.design_toml = d_.text;
    b.fingerprint = plan.fingerprint;
    b.generated = plan.generated;
    b.sobol_offset = plan.sobol_offset;
    b.solver_command = o_.solver.command;
    b.solver_identity = o_.solver.identity;
    campaign_id_ = store_.register_batch(b, plan.cases);
    tx.commit();
  } else {
    campaign_id_ = store_.campaign_id(d_.name);
  }

  jobs_ = ex.slots();
  threads_ = threads_per_case(ex);
  // Cases running side by side share the memory: each is refused up front if its estimate
  // exceeds its share (MPI workers on other hosts check their own machine instead).
  if (ex.ranks() <= 1)
    if (const auto avail = core::available_memory_bytes()) slot_memory_ = std::to_string(*avail / std::size_t(jobs_));
  {
    auto tx = store_.transaction();
    recover_stale();
    run_id_ = store_.begin_run(campaign_id_, jobs_, ex.ranks());
    tx.commit();
  }

  g_stop_signal = 0;
  std::optional<ScopedSignal> on_int(std::in_place, SIGINT, on_stop_signal), on_term(std::in_place, SIGTERM, on_stop_signal);

  auto queue = build_queue();
  if (!o_.quiet)
    say("[{}] {} cases ({} done before, {} to run) on {} {} x {} thread(s); solver {}\n", d_.name, total_, done_,
        queue.size(), jobs_, ex.ranks() > 1 ? "MPI worker(s)" : "slot(s)", threads_, o_.solver.identity);
  run_beds(queue, ex);
  run_cases(queue, ex);

  on_int.reset();
  on_term.reset();
  const int code = g_stop_signal ? 130 : (aborted_ || failed_ > 0) ? 1 : 0;
  {
    auto tx = store_.transaction();
    store_.finish_run(run_id_, g_stop_signal ? "interrupted" : aborted_ ? "aborted" : failed_ > 0 ? "failures" : "complete");
    tx.commit();
  }
  store_.checkpoint();
  if (!o_.quiet)
    say("[{}] {} of {} cases finished, {} failed{} -> {}\n", d_.name, done_, total_, failed_,
        failed_ ? fmt::format(" (lpbf campaign status --db {})", o_.db_label) : "", o_.db_label);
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

int run_campaign(const Design& d, const std::vector<PointBatch>& points, const RunOptions& options, CampaignStore& store,
                 Executor& executor) {
  RunOptions o = options;
  if (o.db_label.empty()) o.db_label = store.path();
  auto rd = store.reader();
  RunPlan plan = plan_points(d, points, o, &rd);
  check_against_database(d, plan, o, &rd);
  Manager m(d, o, store);
  return m.run(plan, executor);
}

int run_campaign(const Design& d, const std::vector<PointBatch>& points, const RunOptions& options, const std::string& db,
                 Executor* executor, bool dry_run) {
  RunOptions o = options;
  if (o.db_label.empty()) o.db_label = db;
  if (o.work_dir.empty()) o.work_dir = sidecar_dir(db, ".cases");
  // Taken before anything is read for planning, so what this run decides from the database
  // stays true until it ends. A dry run writes nothing and takes no lock.
  std::optional<WriterLock> lock;
  if (!dry_run) lock.emplace(db);
  // Prints to a closed pipe fail with EPIPE instead of killing the manager mid-campaign.
  std::optional<ScopedSignal> no_sigpipe;
  if (!dry_run) no_sigpipe.emplace(SIGPIPE, SIG_IGN);
  // Design and points are fully expanded and checked against the database before it is
  // opened for writing, so a refused run leaves the file as it was.
  const bool exists = !is_new_database(db);
  if (o.extend && !exists)
    throw Error(fmt::format("{}: {}; `campaign extend` adds to an existing campaign (use `campaign run`)", db,
                            fs::exists(db) ? "no campaign has run into it" : "no such database"));
  std::optional<ResultsReader> rd;
  if (exists) rd.emplace(db);
  ResultsReader* reader = rd ? &*rd : nullptr;
  RunPlan plan = plan_points(d, points, o, reader);
  if (dry_run) {
    print_dry_run(d, plan, o, reader);
    return 0;
  }
  check_against_database(d, plan, o, reader);
  rd.reset();

  fs::create_directories(fs::absolute(o.work_dir));
  CampaignStore store(db);
  std::unique_ptr<Executor> local;
  Executor* ex = executor;
  if (!ex) {
    local = make_local_executor(o.jobs > 0 ? o.jobs : d.exec.jobs > 0 ? d.exec.jobs : 1);
    ex = local.get();
  }
  Manager m(d, o, store);
  return m.run(plan, *ex);
}

int run_campaign(const RunRequest& req, Executor* executor) {
  const Design d = load_design(req.design_file);
  for (const auto& p : req.points) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
      throw Error(fmt::format("{}: points file not found{}", p.string(), ec ? " (" + ec.message() + ")" : std::string{}));
  }
  RunOptions o;
  o.solver = resolve_solver(d);
  o.db_label = req.db;
  o.design_label = req.design_file.string();
  o.work_dir = req.work_dir;
  o.jobs = req.jobs;
  o.retry_failed = req.retry_failed;
  o.extend = req.extend;
  o.extend_samples = req.extend_samples;
  o.quiet = req.quiet;
  std::vector<PointBatch> extra;
  for (const auto& csv : req.points) extra.push_back({csv.filename().string(), points_from_csv(d, csv), sha256_file(csv)});
  return run_campaign(d, extra, o, req.db, executor, req.dry_run);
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
