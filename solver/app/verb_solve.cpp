// `lpbf solve SCENE.toml --out DIR [--set key=value]... [--threads N]`: one case, the whole
// pipeline. Writes DIR/summary.json (docs/design.md data contract) and, at output.snapshots_s,
// DIR/fields.h5 + DIR/fields.xdmf. Progress on stderr: a live line on a terminal, otherwise one
// log line per output interval. Exit 0: ok; 4: diverged (summary written with the reason);
// 5: failed during the run (summary written if the disk lets it); 2: bad input (message; summary
// with status failed). summary.json is replaced whole (temporary + rename): complete or absent.
// physics.enable = ["analytic"] (rung 0) builds no particles: the Eagar-Tsai summary, in milliseconds.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <omp.h>

#include "solver/app/cli_checks.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"
#include "solver/base/duration.hpp"
#include "solver/run/memory_estimate.hpp"
#include "solver/run/simulation.hpp"
#include "solver/io/scene.hpp"

namespace lpbf::app {

namespace {

// Written to a temporary in the same directory and renamed over `file`, so that a summary is
// complete or absent: a reader (the campaign manager) never sees half of one.
void write_json(const std::filesystem::path& file, const nlohmann::json& j) {
  const auto tmp = std::filesystem::path(file).concat(fmt::format(".tmp.{}", ::getpid()));
  std::error_code ec;
  try {
    {
      std::ofstream out(tmp);
      if (!out) throw Error(fmt::format("{}: cannot write", file.string()));
      out << j.dump(2) << "\n";
      out.close();
      if (!out) throw Error(fmt::format("{}: write failed (disk full or file-size limit?)", file.string()));
    }
    std::filesystem::rename(tmp, file, ec);
    if (ec) throw Error(fmt::format("{}: cannot write: {}", file.string(), ec.message()));
  } catch (const Error&) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

// The summary at the end of a case: a failure to write it fails the case (exit 5), it is not bad input.
void write_final_summary(const std::filesystem::path& file, const nlohmann::json& j) {
  try {
    write_json(file, j);
  } catch (const Error& e) {
    fmt::print(stderr, "lpbf solve: failed: {}\n", e.what());
    throw CLI::RuntimeError(5);
  }
}

}  // namespace

void register_solve(CLI::App& app) {
  auto* cmd = app.add_subcommand("solve", "Run one case: DIR/summary.json, DIR/fields.h5 + DIR/fields.xdmf");
  struct Opts {
    std::string file, out;
    std::vector<std::string> sets;
    int threads = 0;
    std::string max_memory;
  };
  auto opts = std::make_shared<Opts>();
  existing_file(cmd->add_option("scene", opts->file, "scene TOML file")->required(), "scene file");
  cmd->add_option("--out", opts->out, "output directory")->required();
  cmd->add_option("--set", opts->sets, "override a scene key, e.g. --set laser.power_W=150")->take_all();
  whole_number(cmd->add_option("--threads", opts->threads, "OpenMP threads (default: all cores)"), 1);
  cmd->add_option("--max-memory", opts->max_memory,
                  "refuse the case up front if its estimated memory exceeds this (e.g. 8G, 500M; default: env "
                  "LPBF_MAX_MEMORY, else the "
                  "machine's available memory)");
  cmd->callback([opts] {
    if (opts->threads > 0) omp_set_num_threads(opts->threads);
    const std::filesystem::path out_dir = opts->out;
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    if (ec) throw Error(fmt::format("{}: cannot create output directory: {}", out_dir.string(), ec.message()));
    nlohmann::json summary;
    bool running = false;   // errors before the run are bad input (exit 2), during it a failed case (5)
    try {
      const auto scene = io::load_scene(opts->file, opts->sets);
      if (const auto* whole = core::whole_case_model(scene)) {   // rung 0: no particles, no time loop
        fmt::print(stderr, "lpbf solve: physics [{}]: {} (no particles)\n", whole->name, whole->role);
        summary = whole->solve_case(scene);
        write_final_summary(out_dir / "summary.json", summary);
        fmt::print(stderr, "lpbf solve: ok in {:.3g} ms -> {}\n", 1e3 * summary["timing"]["wall_s"].get<double>(),
                   (out_dir / "summary.json").string());
        return;
      }
      const auto base_dir = std::filesystem::path(opts->file).parent_path();
      const auto need = core::estimate_memory(scene, base_dir.string());
      const char* env_limit = std::getenv("LPBF_MAX_MEMORY");
      if (!opts->max_memory.empty())
        core::check_memory(need, core::parse_memory_limit(opts->max_memory, "--max-memory"), "--max-memory");
      else if (env_limit && *env_limit)
        core::check_memory(need, core::parse_memory_limit(env_limit, "LPBF_MAX_MEMORY"),
                           "LPBF_MAX_MEMORY (campaign run: available memory / parallel cases)");
      else if (const auto avail = core::available_memory_bytes())
        core::check_memory(need, *avail, "the machine's available memory (MemAvailable)");
      core::Simulation sim(scene, base_dir);
      if (!sim.auto_note().empty()) fmt::print(stderr, "lpbf solve: physics.enable = auto -> {}\n", sim.auto_note());
      const auto& st = sim.state();
      fmt::print(stderr, "lpbf solve: {} particles, {} grains, physics [{}], {:.3g} ms simulated\n", st.particles.n,
                 st.grains, fmt::join(st.enabled, ", "), 1e3 * st.t_end_s);
      const bool tty = isatty(STDERR_FILENO) != 0;
      double last_print = -1.0;
      std::map<std::string, std::size_t> limited_before;
      core::RunOptions ro;
      ro.out_dir = out_dir;
      ro.on_progress = [&](const core::Progress& p) {
        const double rate = p.wall_s > 0 ? p.steps / p.wall_s : 0.0;
        const double eta = p.t_s > 0 ? p.wall_s * (p.t_end_s - p.t_s) / p.t_s : NAN;
        if (tty) {
          if (p.wall_s - last_print < 0.5 && p.t_s < p.t_end_s) return;
          last_print = p.wall_s;
          fmt::print(stderr, "\r  t = {:.3f}/{:.3f} ms  step {}  dt {:.3g} us  {:.0f} steps/s  active {:.0f}%  ETA {}   ",
                     1e3 * p.t_s, 1e3 * p.t_end_s, p.steps, 1e6 * p.dt_s, rate,
                     100.0 * double(p.active) / double(st.particles.n), duration_text(eta));
        } else if (p.interval) {
          // What held the steps since the last line: the user sees which effect costs the time.
          std::string limits;
          if (p.steps_limited_by)
            for (const auto& [name, n] : *p.steps_limited_by) {
              const std::size_t before = limited_before.count(name) ? limited_before[name] : 0;
              if (n > before) limits += fmt::format(" {} {}", name, n - before);
              limited_before[name] = n;
            }
          fmt::print(stderr, "  t = {:.3f} ms  step {}  dt {:.3g} us  {:.0f} steps/s  active {}  ledger {:.2e}  wall {}  limited by:{}\n",
                     1e3 * p.t_s, p.steps, 1e6 * p.dt_s, rate, p.active, p.balance_error_rel, duration_text(p.wall_s), limits);
        }
      };
      running = true;
      summary = sim.run(ro);
      if (tty) fmt::print(stderr, "\n");
    } catch (const Error& e) {
      try {
        write_json(out_dir / "summary.json", {{"status", "failed"}, {"reason", e.what()}});
      } catch (const Error& also) {
        fmt::print(stderr, "lpbf solve: {}\n", also.what());
      }
      if (!running) throw;
      fmt::print(stderr, "lpbf solve: failed: {}\n", e.what());
      throw CLI::RuntimeError(5);
    }
    write_final_summary(out_dir / "summary.json", summary);
    const std::string status = summary["status"];
    fmt::print(stderr, "lpbf solve: {} in {} ({} steps) -> {}\n", status,
               duration_text(summary["timing"]["wall_s"].get<double>()), summary["counts"]["steps"].get<long long>(),
               (out_dir / "summary.json").string());
    if (status == "diverged") {
      fmt::print(stderr, "lpbf solve: diverged: {}\n", summary["reason"].get<std::string>());
      throw CLI::RuntimeError(4);
    }
    if (status != "ok") {
      fmt::print(stderr, "lpbf solve: {}: {}\n", status, summary.value("reason", std::string()));
      throw CLI::RuntimeError(5);
    }
  });
}

}  // namespace lpbf::app
