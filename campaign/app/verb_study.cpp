// `lpbf study accuracy SCENE.toml --db F.db [--rungs 0,1,2] [--spacings 10e-6,7.5e-6,5e-6]
// [--against DATA.toml] [--format table|csv|json] [--png FILE]`: the fidelity ladder at several
// spacings, run as one campaign into F.db (resumable; cases already there are not rerun), then
// the accuracy report: cost and error of every (rung, spacing) against the finest spacing of the
// fullest rung; with --against, at every measured row of DATA.toml and also against the
// measurements (study_against.hpp).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include <fmt/core.h>

#include "campaign/accuracy_report.hpp"
#include "campaign/output_guard.hpp"
#include "campaign/process.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/study.hpp"
#include "campaign/study_against.hpp"
#include "solver/app/cli_checks.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"
#include "solver/base/printable.hpp"

namespace lpbf::app {

namespace {

namespace fs = std::filesystem;

// scripts/plot_accuracy.py of the source tree this binary was built from.
fs::path plot_script() { return fs::path(LPBF_SCHEMA_DIR).parent_path() / "scripts" / "plot_accuracy.py"; }

// The plot's data file beside the PNG.
fs::path plot_data_file(const fs::path& png) { return fs::path(png).replace_extension(".json"); }

void draw_png(const nlohmann::json& report, const fs::path& png) {
  const fs::path json_file = plot_data_file(png);
  {
    std::ofstream out(json_file);
    out << report.dump(2) << "\n";
    if (!out) throw Error(fmt::format("{}: cannot write the report for the plot", json_file.string()));
  }
  const fs::path script = plot_script();
  if (!fs::is_regular_file(script)) throw Error(fmt::format("--png: plotting script {} not found", script.string()));
  try {
    campaign::capture_output({"/usr/bin/python3", script.string(), json_file.string(), png.string()}, 300.0);
  } catch (const Error& e) {
    throw Error(fmt::format("--png {}: {}", png.string(), e.what()));
  }
  fmt::print(stderr, "study accuracy: plot {} (data {})\n", png.string(), json_file.string());
}

}  // namespace

void register_study(CLI::App& app) {
  auto* study = app.add_subcommand("study", "Studies run as campaigns: the accuracy study of the fidelity ladder");
  study->require_subcommand(1);
  struct Opts {
    campaign::StudyRequest req;
    std::string format = "table", png, against;
    bool report_only = false;
  };
  auto o = std::make_shared<Opts>();
  auto* acc = study->add_subcommand(
      "accuracy",
      "Run the fidelity ladder (rung 0 analytic, 1 conduction, 2 + phase change/radiation/plate sink/kinetics, 3 + melt flow) "
      "at several spacings as one campaign, then report wall/CPU time, memory and the relative error of melt-pool size, "
      "peak T, cooling rate and alpha_ms against the finest spacing of the fullest rung, with observed orders of convergence");
  existing_file(acc->add_option("scene", o->req.scene_file, "scene TOML file")->required(), "scene file");
  acc->add_option("--db", o->req.db, "results database (created if missing; the study is a campaign in it)")->required();
  acc->add_option("--rungs", o->req.rungs, "ladder rungs, comma-separated (default 0,1,2)")->delimiter(',');
  acc->add_option("--spacings", o->req.spacings_m, "particle spacings p [m], comma-separated (default 10e-6,7.5e-6,5e-6)")
      ->delimiter(',');
  existing_file(acc->add_option("--against", o->against,
                                "measured data: a calibration file's [calibration] data, set, input, target and filter "
                                "entries without parameters; runs every rung and spacing at each measured row and adds the "
                                "mean relative error against the measurements per target"),
                "measured-data map");
  acc->add_option("--set", o->req.sets, "override a base-scene key, e.g. --set laser.cool_down_s=5e-4")->take_all();
  one_of(acc->add_option("--format", o->format, "report format"), {"table", "csv", "json"});
  acc->add_option("--png", o->png,
                  "also draw error vs wall time to this PNG: one line per quantity, Pareto front marked; with --against one "
                  "panel per target, one line per rung, error against the measurements");
  whole_number(acc->add_option("--jobs,-j", o->req.jobs, "cases at once (default 1: each case gets every core, so wall times compare)"),
               1);
  number_at_least(acc->add_option("--timeout", o->req.timeout_s, "per-case wall-clock limit [s] (default 3600; 0 = none)"), 0.0);
  acc->add_option("--name", o->req.name, "campaign name (default: derived from the scene, rungs, spacings and --set)");
  acc->add_option("--work", o->req.work_dir, "directory for case work dirs (default: the database file name plus .cases, e.g. F.db.cases)");
  acc->add_flag("--report-only", o->report_only, "run nothing: report what the database holds");
  acc->add_flag("--quiet,-q", o->req.quiet, "no progress line");
  acc->callback([o] {
    auto& req = o->req;
    if (!o->png.empty()) {
      campaign::refuse_output_onto_database("--png", o->png, req.db);
      campaign::refuse_output_onto_database("--png (its data file)", plot_data_file(o->png), req.db);
    }
    std::optional<campaign::MeasuredStudy> measured;
    if (!o->against.empty()) {
      measured = campaign::load_measured_study(o->against, req);
      fmt::print(stderr, "{}", printable_lines(calibrate::empty_target_warnings(measured->problem, measured->table)));
    }
    campaign::validate(req);
    const int code = o->report_only ? 0 : campaign::run_accuracy_study(req);
    if (code == 130) throw CLI::RuntimeError(code);
    campaign::ResultsReader rd(req.db);
    const auto report = measured ? campaign::against_report(rd, req, *measured) : campaign::accuracy_report(rd, req);
    if (o->format == "json") fmt::print("{}\n", report.dump(2));
    else if (o->format == "csv")
      fmt::print("{}", measured ? campaign::format_against_csv(report) : campaign::format_accuracy_csv(report));
    else fmt::print("{}", measured ? campaign::format_against_table(report) : campaign::format_accuracy_table(report));
    std::fflush(stdout);
    if (!o->png.empty()) draw_png(report, o->png);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace lpbf::app
