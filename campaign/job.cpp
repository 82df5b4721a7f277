#include "campaign/job.hpp"

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/core.h>

#include "solver/base/sha256.hpp"
#include "campaign/store/summary_columns.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;
using nlohmann::json;

std::string hostname() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

json to_json(const Job& j) {
  json env = json::array();
  for (const auto& [k, v] : j.env) env.push_back({k, v});
  return {{"kind", j.kind == Job::Kind::Case ? "case" : "bed"}, {"id", j.id}, {"attempt_id", j.attempt_id}, {"argv", j.argv},
          {"env", env}, {"workdir", j.workdir}, {"timeout_s", j.timeout_s}};
}

Job job_from_json(const json& j) {
  Job out;
  out.kind = j.at("kind") == "case" ? Job::Kind::Case : Job::Kind::Bed;
  out.id = j.at("id");
  out.attempt_id = j.at("attempt_id");
  out.argv = j.at("argv").get<std::vector<std::string>>();
  for (const auto& e : j.at("env")) out.env.emplace_back(e[0], e[1]);
  out.workdir = j.at("workdir");
  out.timeout_s = j.at("timeout_s");
  return out;
}

json to_json(const Outcome& o) {
  json arts = json::array();
  for (const auto& a : o.artifacts) arts.push_back({{"kind", a.kind}, {"path", a.path}, {"sha256", a.sha256}, {"bytes", a.bytes}});
  return {{"id", o.id}, {"attempt_id", o.attempt_id}, {"status", to_string(o.status)}, {"reason", o.reason}, {"have_exit", o.have_exit},
          {"exit_code", o.exit.exit_code}, {"term_signal", o.exit.term_signal}, {"timed_out", o.exit.timed_out},
          {"wall_s", o.exit.wall_s}, {"user_s", o.exit.user_s}, {"sys_s", o.exit.sys_s}, {"max_rss_kB", o.exit.max_rss_kB},
          {"stderr_tail", o.stderr_tail}, {"summary_text", o.summary_text}, {"artifacts", arts}, {"host", o.host},
          {"worker", o.worker}, {"pid", o.pid}, {"pid_start_ticks", o.pid_start_ticks}};
}

Outcome outcome_from_json(const json& j) {
  Outcome o;
  o.id = j.at("id");
  o.attempt_id = j.at("attempt_id");
  o.status = parse_attempt_status(j.at("status").get<std::string>());
  o.reason = j.at("reason");
  o.have_exit = j.at("have_exit");
  o.exit.exit_code = j.at("exit_code");
  o.exit.term_signal = j.at("term_signal");
  o.exit.timed_out = j.at("timed_out");
  o.exit.wall_s = j.at("wall_s");
  o.exit.user_s = j.at("user_s");
  o.exit.sys_s = j.at("sys_s");
  o.exit.max_rss_kB = j.at("max_rss_kB");
  o.stderr_tail = j.at("stderr_tail");
  o.summary_text = j.at("summary_text");
  for (const auto& a : j.at("artifacts")) o.artifacts.push_back({a.at("kind"), a.at("path"), a.at("sha256"), a.at("bytes")});
  o.host = j.at("host");
  o.worker = j.at("worker");
  o.pid = j.at("pid");
  o.pid_start_ticks = j.at("pid_start_ticks");
  return o;
}

Child start_job(const Job& job) {
  SpawnSpec spec;
  spec.argv = job.argv;
  spec.env = child_environment(job.env);
  spec.cwd = job.workdir;
  spec.stdout_file = fs::path(job.workdir) / "stdout.txt";
  spec.stderr_file = fs::path(job.workdir) / "stderr.txt";
  spec.timeout_s = job.timeout_s;
  return Child::spawn(spec);
}

namespace {

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string signal_text(int sig) {
  const char* name = sigabbrev_np(sig);
  return fmt::format("killed by signal {} (SIG{})", sig, name ? name : "?");
}

// What JSON writers print for non-finite doubles (Python: NaN/Infinity; others: nan/inf).
bool mentions_nonfinite(const std::string& text) {
  for (const char* t : {"NaN", "nan", "Infinity", "inf"}) {
    for (auto pos = text.find(t); pos != std::string::npos; pos = text.find(t, pos + 1)) {
      const char before = pos ? text[pos - 1] : ' ';
      if (before == ':' || before == ' ' || before == '-' || before == '[' || before == ',') return true;
    }
  }
  return false;
}

void classify_case(Outcome& o, const Job& job, const ExitInfo* exit) {
  const auto summary_path = fs::path(job.workdir) / "summary.json";
  if (exit && exit->timed_out) {
    o.status = AttemptStatus::Timeout;
    o.reason = fmt::format("wall-clock limit {:g} s exceeded; process group killed", job.timeout_s);
    return;
  }
  if (fs::is_regular_file(summary_path)) {
    o.summary_text = read_file(summary_path);
    json s;
    try {
      s = json::parse(o.summary_text);
    } catch (const json::parse_error& e) {
      o.summary_text.clear();
      if (mentions_nonfinite(read_file(summary_path))) {
        o.status = AttemptStatus::Nonfinite;
        o.reason = "summary.json contains a non-finite number (NaN/Inf)";
      } else {
        o.status = AttemptStatus::Failed;
        o.reason = fmt::format("summary.json is not valid JSON: {}", e.what());
      }
      return;
    }
    const std::string st = s.is_object() ? s.value("status", "") : "";
    const std::string sreason = s.is_object() && s.contains("reason") && s["reason"].is_string() ? s["reason"].get<std::string>() : "";
    if (st == "ok") {
      bool nonfinite = false;
      const auto problems = check_summary(s, nonfinite);
      if (!problems.empty()) {
        o.status = nonfinite ? AttemptStatus::Nonfinite : AttemptStatus::Failed;
        o.reason = "summary.json: " + problems;
      } else if (exit && exit->exit_code != 0) {
        o.status = AttemptStatus::Failed;
        o.reason = fmt::format("summary.json says ok but the solver {}", exit->term_signal ? signal_text(exit->term_signal)
                                                                                       : fmt::format("exited with code {}", exit->exit_code));
      } else {
        o.status = AttemptStatus::Ok;
      }
    } else if (st == "diverged") {
      o.status = AttemptStatus::Diverged;
      o.reason = sreason.empty() ? "solver reported divergence" : sreason;
    } else if (st == "failed" || st == "timeout") {
      o.status = AttemptStatus::Failed;
      o.reason = fmt::format("solver reported {}{}", st, sreason.empty() ? "" : ": " + sreason);
    } else {
      o.status = AttemptStatus::Failed;
      o.reason = fmt::format("summary.json has no valid status (got '{}')", st);
    }
    if (!has_result(o.status)) o.summary_text.clear();
    return;
  }
  if (!exit) {
    o.status = AttemptStatus::Failed;
    o.reason = "no summary.json";
  } else if (exit->term_signal) {
    o.status = AttemptStatus::Crashed;
    o.reason = signal_text(exit->term_signal);
  } else {
    o.status = AttemptStatus::Failed;
    o.reason = exit->exit_code == 0 ? "solver exited 0 without writing summary.json"
                                    : fmt::format("solver exited with code {} without summary.json", exit->exit_code);
  }
}

void classify_bed(Outcome& o, const Job& job, const ExitInfo* exit) {
  const auto bed = fs::path(job.workdir) / "bed.h5";
  o.summary_text = read_file(fs::path(job.workdir) / "stdout.txt");
  if (exit && exit->timed_out) {
    o.status = AttemptStatus::Failed;
    o.reason = fmt::format("bed: wall-clock limit {:g} s exceeded", job.timeout_s);
  } else if (exit && exit->term_signal) {
    o.status = AttemptStatus::Failed;
    o.reason = "bed: " + signal_text(exit->term_signal);
  } else if (exit && exit->exit_code != 0) {
    o.status = AttemptStatus::Failed;
    o.reason = fmt::format("bed: exit code {}", exit->exit_code);
  } else if (!fs::is_regular_file(bed)) {
    o.status = AttemptStatus::Failed;
    o.reason = "bed: no bed.h5 written";
  } else {
    o.status = AttemptStatus::Ok;
  }
}

}  // namespace

Outcome classify(const Job& job, const ExitInfo* exit) {
  Outcome o;
  o.id = job.id;
  o.attempt_id = job.attempt_id;
  o.host = hostname();
  if (exit) {
    o.have_exit = true;
    o.exit = *exit;
  }
  o.stderr_tail = file_tail(fs::path(job.workdir) / "stderr.txt");
  if (job.kind == Job::Kind::Case) classify_case(o, job, exit);
  else classify_bed(o, job, exit);
  if (has_result(o.status)) {
    // Checksums of what the solver left (HDF5 fields, XDMF, the summary itself, the bed).
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(job.workdir, ec)) {
      const auto name = e.path().filename().string();
      const auto ext = e.path().extension().string();
      if (!e.is_regular_file() || !(ext == ".h5" || ext == ".xdmf" || name == "summary.json")) continue;
      o.artifacts.push_back({name, fs::absolute(e.path()).string(), sha256_file(e.path()), static_cast<std::int64_t>(e.file_size())});
    }
  }
  return o;
}

}  // namespace lpbf::campaign
