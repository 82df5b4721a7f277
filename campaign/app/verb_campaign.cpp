// `lpbf campaign run|extend|status`: expand a design and run it into a results database,
// add points to it, or report its progress. Under mpirun, `run`/`extend` use every rank.
#include <cstdio>
#include <memory>

#include <fmt/core.h>

#include "campaign/manager.hpp"
#include "campaign/status.hpp"
#include "solver/app/cli_checks.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/printable.hpp"

namespace lpbf::app {

namespace {

void add_run_options(CLI::App* cmd, campaign::RunRequest& r) {
  existing_file(cmd->add_option("design", r.design_file, "design TOML file")->required(), "design file");
  cmd->add_option("--db", r.db, "results database (SQLite; created if missing)")->required();
  whole_number(cmd->add_option("--jobs,-j", r.jobs,
                               "cases at once (default: [execution] jobs, else 1); OpenMP threads per case = cores / jobs"),
               1);
  existing_file(cmd->add_option("--points", r.points, "extra design points from a CSV file (header: dotted scene keys)"),
                "--points file");
  cmd->add_option("--work", r.work_dir, "directory for case work dirs and beds (default: the database file name plus .cases, e.g. F.db.cases)");
  cmd->add_flag("--quiet,-q", r.quiet, "no progress line");
}

}  // namespace

void register_campaign(CLI::App& app) {
  auto* camp = app.add_subcommand("campaign", "Run a design into a results database, extend it, or report its status");
  camp->require_subcommand(1);

  auto run = std::make_shared<campaign::RunRequest>();
  auto* r = camp->add_subcommand("run", "Expand DESIGN.toml, run every case not yet finished, store results (resumable)");
  add_run_options(r, *run);
  r->add_flag("--dry-run", run->dry_run, "print the expanded points and which are new; run and store nothing");
  r->add_flag("--retry-failed", run->retry_failed, "give cases whose attempts were used up another round");
  r->callback([run] {
    if (const int code = campaign::campaign_run_main(*run); code != 0) throw CLI::RuntimeError(code);
  });

  auto ext = std::make_shared<campaign::RunRequest>();
  auto* e = camp->add_subcommand("extend", "Add points to an existing campaign (new LHS/Sobol samples, edited levels, a CSV) and run them");
  add_run_options(e, *ext);
  whole_number(e->add_option("--samples", ext->extend_samples, "lhs/sobol: number of new samples"), 1);
  e->add_flag("--dry-run", ext->dry_run, "print the points that would be added");
  e->callback([ext] {
    ext->extend = true;
    if (const int code = campaign::campaign_run_main(*ext); code != 0) throw CLI::RuntimeError(code);
  });

  struct StatusOpts {
    std::string db, campaign;
    bool json = false;
  };
  auto st = std::make_shared<StatusOpts>();
  auto* s = camp->add_subcommand("status", "Cases by status, manager liveness, ETA, failures with reasons (read-only)");
  s->add_option("--db", st->db, "results database")->required();
  s->add_option("--campaign", st->campaign, "only this campaign");
  s->add_flag("--json", st->json, "machine-readable output");
  s->callback([st] {
    campaign::ResultsReader rd(st->db);
    const auto status = campaign::campaign_status(rd, st->campaign, st->db);
    if (st->json) fmt::print("{}\n", status.dump(2));
    else fmt::print("{}", printable_lines(campaign::format_status(status, st->db)));
  });
}

}  // namespace lpbf::app
