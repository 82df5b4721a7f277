#include "campaign/status.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <vector>

#include <fmt/core.h>

#include "campaign/job.hpp"
#include "campaign/process.hpp"
#include "campaign/writer_lock.hpp"
#include "solver/base/error.hpp"
#include "solver/base/duration.hpp"

namespace lpbf::campaign {

using nlohmann::json;

namespace {

// Seconds since an ISO 8601 UTC stamp written by utc_now().
double age_s(const std::string& iso) {
  std::tm tm{};
  if (!strptime(iso.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) return NAN;
  const auto t = timegm(&tm);
  return std::difftime(std::time(nullptr), t);
}

struct RunRow {
  std::string host;
  pid_t pid = 0;
  double heartbeat_age_s = NAN;
};

struct Liveness {
  std::string state;  // running | unresponsive | dead
  std::string why;
};

// Whether the manager of an unfinished run lives. The writer lock answers for any host the
// database's file system shares it with; without a lock file (a manager that could not leave
// one) the pid is checked on this host and the heartbeat's age anywhere.
Liveness judge(const RunRow& run, const LockProbe& lock) {
  const bool stale = !(run.heartbeat_age_s <= kHeartbeatLimit_s);
  const auto silent = fmt::format("no heartbeat for {} (limit {:.0f} s)", duration_text(run.heartbeat_age_s), kHeartbeatLimit_s);
  if (lock.state == LockProbe::State::Held) {
    if (lock.holder && (lock.holder->pid != run.pid || lock.holder->host != run.host))
      return {"dead", fmt::format("another manager holds the database now: {}", describe(*lock.holder))};
    if (stale) return {"unresponsive", silent + " although it still holds the database's lock; stopped or stuck?"};
    return {"running", ""};
  }
  if (lock.state == LockProbe::State::Free) {
    const bool gone = lock.holder && lock.holder->host == hostname() && !process_alive(lock.holder->pid, lock.holder->start_ticks);
    return {"dead", gone ? fmt::format("pid {} is gone", lock.holder->pid) : std::string("no process holds the database's lock")};
  }
  if (run.host == hostname() && process_start_ticks(run.pid) == 0) return {"dead", fmt::format("pid {} is gone", run.pid)};
  if (stale) return {"dead", silent};
  return {"running", ""};
}

}  // namespace

json campaign_status(ResultsReader& rd, const std::string& only, const std::string& db_file) {
  const LockProbe lock = probe_writer_lock(db_file.empty() ? rd.path() : db_file);
  json out = {{"campaigns", json::array()}};
  for (const auto& camp : rd.campaigns(only)) {
    json c = {{"name", camp.name}};
    const PointCounts points = rd.point_counts(camp.id);
    c["points"] = points.points;
    c["dropped"] = points.points - points.with_case;
    c["cases"] = points.cases;
    json counts = {{"ok", 0}, {"diverged", 0}, {"failed", 0}, {"crashed", 0}, {"timeout", 0}, {"nonfinite", 0}, {"running", 0}, {"queued", 0}};
    for (const auto& [state, n] : rd.case_states(camp.id)) counts[state] = n;
    c["counts"] = counts;
    const std::vector<double> w = rd.result_walls_s(camp.id);
    const double median = w.empty() ? NAN : w[w.size() / 2];
    c["median_wall_s"] = w.empty() ? json(nullptr) : json(median);
    int jobs = 1;
    if (const auto run = rd.latest_run(camp.id)) {
      jobs = static_cast<int>(run->jobs);
      const RunRow row{run->host, static_cast<pid_t>(run->pid), age_s(run->heartbeat_utc)};
      const Liveness live = !run->finished_utc ? judge(row, lock) : Liveness{"finished", ""};
      c["manager"] = {{"host", run->host},
                      {"pid", run->pid},
                      {"jobs", jobs},
                      {"mpi_ranks", run->mpi_ranks},
                      {"started_utc", run->started_utc},
                      {"heartbeat_utc", run->heartbeat_utc},
                      {"state", live.state},
                      {"liveness", live.why},
                      {"active", live.state == "running" || live.state == "unresponsive"},
                      {"dead_since_utc", live.state == "dead" ? json(run->heartbeat_utc) : json(nullptr)},
                      {"finished_utc", run->finished_utc ? json(*run->finished_utc) : json(nullptr)},
                      {"outcome", run->outcome}};
    }
    const auto remaining = counts["running"].get<long>() + counts["queued"].get<long>();
    c["eta_s"] = (w.empty() || remaining == 0) ? (remaining == 0 ? json(0.0) : json(nullptr))
                                               : json(median * std::ceil(static_cast<double>(remaining) / std::max(1, jobs)));
    json f = json::array();
    auto opt = [](const std::optional<std::int64_t>& v) { return v ? json(*v) : json(nullptr); };
    for (const auto& r : rd.failures(camp.id))
      f.push_back({{"case_id", r.case_id},
                   {"status", r.status},
                   {"reason", r.reason},
                   {"exit_code", opt(r.exit_code)},
                   {"signal", opt(r.signal)},
                   {"attempt", r.attempt_no},
                   {"workdir", r.workdir},
                   {"stderr_tail", r.stderr_tail},
                   {"values", r.values}});
    c["failures"] = f;
    out["campaigns"].push_back(std::move(c));
  }
  if (!only.empty() && out["campaigns"].empty()) throw Error(fmt::format("no campaign named '{}' in this database", only));
  return out;
}

std::string format_status(const json& st, const std::string& db_path) {
  std::string s;
  if (st["campaigns"].empty()) return fmt::format("{}: no campaigns yet\n", db_path);
  for (const auto& c : st["campaigns"]) {
    const auto& n = c["counts"];
    s += fmt::format("campaign '{}' in {}: {} points ({} dropped by constraints), {} cases\n", c["name"].get<std::string>(), db_path,
                     c["points"].get<long>(), c["dropped"].get<long>(), c["cases"].get<long>());
    s += fmt::format("  ok {}  diverged {}  failed {}  crashed {}  timeout {}  nonfinite {}  running {}  queued {}\n",
                     n["ok"].get<long>(), n["diverged"].get<long>(), n["failed"].get<long>(), n["crashed"].get<long>(),
                     n["timeout"].get<long>(), n["nonfinite"].get<long>(), n["running"].get<long>(), n["queued"].get<long>());
    if (c.contains("manager")) {
      const auto& m = c["manager"];
      const auto state = m["state"].get<std::string>();
      const auto beat = duration_text(age_s(m["heartbeat_utc"].get<std::string>()));
      if (state == "running" || state == "unresponsive")
        s += fmt::format("  manager: {} (pid {} on {}, {} {}), last heartbeat {} ago{}\n", state == "running" ? "running" : "not responding",
                         m["pid"].get<long>(), m["host"].get<std::string>(), m["jobs"].get<int>(),
                         m["mpi_ranks"].get<long>() > 1 ? "MPI workers" : "slots", beat,
                         state == "running" ? "" : "; " + m["liveness"].get<std::string>());
      else if (state == "dead")
        s += fmt::format("  manager: dead since {} (pid {} on {}, last heartbeat {} ago; {}); `lpbf campaign run` recovers its cases\n",
                         m["dead_since_utc"].get<std::string>(), m["pid"].get<long>(), m["host"].get<std::string>(), beat,
                         m["liveness"].get<std::string>());
      else
        s += fmt::format("  manager: not running (last run {}: {})\n", m["started_utc"].get<std::string>(),
                         m["outcome"].get<std::string>().empty() ? "stopped without finishing" : m["outcome"].get<std::string>());
    }
    const bool left = n["running"].get<long>() + n["queued"].get<long>() > 0;
    s += fmt::format("  median case wall {}{}\n", c["median_wall_s"].is_null() ? "?" : fmt::format("{:.3g} s", c["median_wall_s"].get<double>()),
                     left ? fmt::format(", ETA {}", c["eta_s"].is_null() ? "?" : duration_text(c["eta_s"].get<double>())) : "");
    if (!c["failures"].empty()) s += "  failures (latest attempt):\n";
    for (const auto& f : c["failures"]) {
      std::string code = !f["signal"].is_null() ? fmt::format("signal {}", f["signal"].get<long>())
                         : !f["exit_code"].is_null() ? fmt::format("exit {}", f["exit_code"].get<long>()) : "";
      s += fmt::format("    {}  {:<9} {}{}  attempt {}  {}\n", f["case_id"].get<std::string>().substr(0, 12), f["status"].get<std::string>(),
                       f["reason"].get<std::string>(), code.empty() ? "" : " (" + code + ")", f["attempt"].get<long>(),
                       f["values"].dump());
      auto tail = f["stderr_tail"].get<std::string>();
      while (!tail.empty() && (tail.back() == '\n' || tail.back() == ' ')) tail.pop_back();
      if (!tail.empty()) s += fmt::format("        stderr: {}\n", tail.substr(tail.rfind('\n') == std::string::npos ? 0 : tail.rfind('\n') + 1));
      s += fmt::format("        work dir: {}\n", f["workdir"].get<std::string>());
    }
  }
  return s;
}

}  // namespace lpbf::campaign
