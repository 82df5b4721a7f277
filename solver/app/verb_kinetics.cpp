// `lpbf kinetics`: run the Ti-6Al-4V phase model on one temperature history (a CSV or a
// constant-rate ramp) and print the final fractions as JSON; optionally trace every step.
#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/core.h>
#include <fmt/os.h>
#include <nlohmann/json.hpp>

#include "solver/app/cli_checks.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/temperature_history.hpp"
#include "solver/kinetics/history.hpp"
#include "solver/kinetics/kinetics.hpp"

namespace lpbf::app {

namespace {

struct KineticsOpts {
  std::string model, initial, history, trace, scene;
  double from_K = 0, rate_K_per_s = 0, to_K = 0;
  std::vector<std::string> sets;
};

void run_kinetics(const KineticsOpts& o, const CLI::App& cmd) {
  const bool ramp = cmd.count("--from") + cmd.count("--rate") + cmd.count("--to") > 0;
  if (o.history.empty() && !ramp)
    throw Error("kinetics: give a temperature history: --history FILE.csv, or --from T_K --rate K_per_s --to T_K");
  if (ramp && (!cmd.count("--from") || !cmd.count("--rate") || !cmd.count("--to")))
    throw Error("kinetics: a ramp needs all three of --from T_K, --rate K_per_s and --to T_K");

  std::vector<std::string> sets = o.sets;
  if (!o.model.empty()) sets.push_back("kinetics.model=" + o.model);
  if (!o.initial.empty()) sets.push_back("kinetics.initial=" + o.initial);
  const auto scene = o.scene.empty() ? io::load_scene_string("", "<defaults>", sets) : io::load_scene(o.scene, sets);
  const auto model_name = io::scene_value(scene, "kinetics.model").get<std::string>();
  const auto initial_name = io::scene_value(scene, "kinetics.initial").get<std::string>();
  const auto model = kinetics::make_phase_model(model_name, kinetics::params_from_scene(scene));

  std::vector<double> t_s, T_K;
  std::vector<std::size_t> lines;
  nlohmann::json source;
  if (!o.history.empty()) {
    auto h = io::read_temperature_history(o.history);
    t_s = std::move(h.t_s);
    T_K = std::move(h.T_K);
    lines = std::move(h.line);
    source = {{"history", o.history}};
  } else {
    auto h = kinetics::constant_rate_history(o.from_K, o.rate_K_per_s, o.to_K);
    t_s = std::move(h.t_s);
    T_K = std::move(h.T_K);
    source = {{"from_K", o.from_K}, {"rate_K_per_s", o.rate_K_per_s}, {"to_K", o.to_K}};
  }

  std::unique_ptr<fmt::ostream> trace;
  if (!o.trace.empty()) {
    try {
      trace = std::make_unique<fmt::ostream>(fmt::output_file(o.trace));
    } catch (const std::system_error& e) {
      throw Error(fmt::format("--trace {}: cannot write: {}", o.trace, e.what()));
    }
    trace->print("t_s,T_K,beta,alpha_gb,alpha_wid,alpha_ms,cooling_rate_K_per_s\n");
  }
  kinetics::TraceFn fn;
  if (trace)
    fn = [&](double t, double T, const kinetics::PhaseState& s) {
      trace->print("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", t, T, s.beta[0], s.alpha_gb[0],
                   s.alpha_wid[0], s.alpha_ms[0], s.cooling_rate_K_per_s[0]);
    };
  // Errors of the integration name the CSV row, or the ramp point with its time and temperature.
  const kinetics::PointName point = [&](std::size_t k) {
    return lines.empty() ? fmt::format("ramp point {} (t = {:g} s, T = {:g} K)", k + 1, t_s[k], T_K[k])
                         : fmt::format("{}:{}", o.history, lines[k]);
  };
  const auto r = kinetics::run_history(*model, t_s, T_K, kinetics::initial_from_string(initial_name), fn, point);
  if (trace) trace->close();

  nlohmann::json out = {
      {"model", model_name},          {"initial", initial_name},
      {"beta", r.final.beta},         {"alpha_gb", r.final.alpha_gb},
      {"alpha_wid", r.final.alpha_wid}, {"alpha_ms", r.final.alpha_ms},
      {"peak_T_K", r.peak_T_K},       {"final_T_K", T_K.back()},
      {"duration_s", r.duration_s},   {"steps", r.steps},
      {"source", source},
  };
  if (!o.trace.empty()) out["trace"] = o.trace;
  fmt::print("{}\n", out.dump(2));
}

}  // namespace

void register_kinetics(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "kinetics",
      "Run the Ti-6Al-4V phase model on a temperature history and print the final fractions as JSON");
  auto o = std::make_shared<KineticsOpts>();
  one_of(cmd->add_option("--model", o->model, "phase model (default: the scene's kinetics.model, murgau)"),
         {"murgau", "nitzler"});
  auto* hist = existing_file(cmd->add_option("--history", o->history, "CSV with header t_s,T_K, time strictly increasing"),
                             "--history file");
  auto* from = cmd->add_option("--from", o->from_K, "ramp start temperature [K]");
  auto* rate = cmd->add_option("--rate", o->rate_K_per_s, "ramp rate magnitude [K/s] (cooling or heating by --from/--to)");
  auto* to = cmd->add_option("--to", o->to_K, "ramp end temperature [K]");
  for (auto* r : {from, rate, to}) hist->excludes(r);
  one_of(cmd->add_option("--initial", o->initial, "starting microstructure (default: the scene's kinetics.initial, alpha_ms)"),
         {"alpha_ms", "beta"});
  cmd->add_option("--trace", o->trace, "write t_s,T_K and the fractions after every step to this CSV");
  existing_file(cmd->add_option("--scene", o->scene, "take kinetics.* and material.solidus_K from this scene"),
                "--scene file");
  cmd->add_option("--set", o->sets, "override a scene key, e.g. --set kinetics.Ms_K=900")->take_all();
  cmd->callback([o, cmd] { run_kinetics(*o, *cmd); });
}

}  // namespace lpbf::app
