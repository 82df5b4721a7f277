// `lpbf surrogate fit | predict | map`: fit a GP or quadratic surface on a campaign's finished
// cases (stored in the database's `surrogate` table, optionally also as a JSON file),
// cross-validate it and print its Sobol' indices; predict at points; predict a power x speed
// grid to CSV (and draw the process map with scripts/process_map.py).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "campaign/output_guard.hpp"
#include "campaign/process.hpp"
#include "campaign/store/database.hpp"
#include "campaign/surrogate/cross_validation.hpp"
#include "campaign/surrogate/model_store.hpp"
#include "campaign/surrogate/sobol_indices.hpp"
#include "solver/app/cli_checks.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"

namespace lpbf::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using surrogate::Surrogate;

constexpr const char* kPower = "laser.power_W";
constexpr const char* kSpeed = "laser.speed_m_per_s";

// "k=v,k=v" -> map; values must be numbers.
std::map<std::string, double> parse_assignments(const std::vector<std::string>& items, const char* option) {
  std::map<std::string, double> out;
  for (const auto& item : items) {
    std::size_t b = 0;
    while (b <= item.size()) {
      const auto e = std::min(item.find(',', b), item.size());
      const std::string a = item.substr(b, e - b);
      b = e + 1;
      if (a.empty()) continue;
      const auto eq = a.find('=');
      char* end = nullptr;
      const double v = eq == std::string::npos ? 0.0 : std::strtod(a.c_str() + eq + 1, &end);
      if (eq == std::string::npos || eq == 0 || end == a.c_str() + eq + 1 || *end != '\0' || !std::isfinite(v))
        throw Error(fmt::format("{} '{}': expected key=number, e.g. laser.power_W=150", option, a));
      out[a.substr(0, eq)] = v;
    }
  }
  return out;
}

// One row of model inputs from named values; every input must be given, nothing else.
Eigen::RowVectorXd input_row(const Surrogate& m, const std::map<std::string, double>& values, const char* option) {
  Eigen::RowVectorXd x(static_cast<Eigen::Index>(m.inputs().size()));
  for (std::size_t k = 0; k < m.inputs().size(); ++k) {
    const auto it = values.find(m.inputs()[k]);
    if (it == values.end())
      throw Error(fmt::format("{}: the model of {} needs {} (its inputs: {})", option, m.response(), m.inputs()[k],
                              fmt::join(m.inputs(), ", ")));
    x[static_cast<Eigen::Index>(k)] = it->second;
  }
  for (const auto& [k, v] : values)
    if (std::find(m.inputs().begin(), m.inputs().end(), k) == m.inputs().end())
      throw Error(fmt::format("{}: '{}' is not an input of the model of {} (its inputs: {})", option, k, m.response(),
                              fmt::join(m.inputs(), ", ")));
  return x;
}

std::string fmt_cv(const json& cv) {
  if (!cv.is_object()) return "not cross-validated";
  return fmt::format("{}-fold CV: RMSE {:.4g}, relative RMSE {:.3f} (1 = no better than the mean), max |error| {:.4g}, "
                     "mean z^2 {:.2f} (~1 = honest sd)",
                     cv.at("folds").get<int>(), cv.at("rmse").get<double>(), cv.at("relative_rmse").get<double>(),
                     cv.at("max_abs_error").get<double>(), cv.at("mean_squared_z").get<double>());
}

void print_sobol(const Surrogate& m) {
  const auto f = [&m](const Eigen::MatrixXd& X) { return Eigen::VectorXd(m.predict(X).mean); };
  const auto s = surrogate::sobol_indices(f, m.box(), 4096, 200, 1);
  fmt::print("Sobol' indices of {} on the surrogate (Saltelli/Jansen, {} evaluations, inputs uniform over the training box):\n",
             m.response(), s.evaluations);
  fmt::print("  {:<28} {:>16} {:>16}\n", "input", "first order S", "total ST");
  for (std::size_t k = 0; k < m.inputs().size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    fmt::print("  {:<28} {:>8.3f} ± {:<5.3f} {:>8.3f} ± {:<5.3f}\n", m.inputs()[k], s.first[i], s.first_ci95[i], s.total[i],
               s.total_ci95[i]);
  }
}

fs::path process_map_script() {
  // build/lpbf -> <source>/scripts/process_map.py (also when the build dir is elsewhere in the tree).
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  for (fs::path d = exe.parent_path(); !d.empty() && d != d.root_path(); d = d.parent_path())
    if (fs::is_regular_file(d / "scripts/process_map.py")) return d / "scripts/process_map.py";
  throw Error(fmt::format("--png: scripts/process_map.py not found above {}; draw the map with "
                          "scripts/process_map.py MAP.csv --out MAP.png",
                          exe.string()));
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw Error(fmt::format("{}: cannot write", path));
}

struct FitOpts {
  std::string db, campaign, response, kind = "gp", kernel = "matern52", out;
  std::vector<std::string> inputs;
  int folds = 5;
  unsigned seed = 1;
  bool no_sobol = false;
};

void run_fit(const FitOpts& o) {
  campaign::refuse_output_onto_database("--out", o.out, o.db);
  surrogate::ModelSpec spec;
  spec.kind = surrogate::model_kind_from_name(o.kind);
  spec.gp.kernel = surrogate::kernel_from_name(o.kernel);
  spec.gp.seed = o.seed;
  surrogate::TrainingSet t;
  {
    campaign::ResultsReader rd(o.db);
    t = surrogate::load_training_set(rd, o.campaign, o.inputs, o.response);
  }
  Surrogate m = Surrogate::fit(spec, t.inputs, t.response, t.X, t.y);
  if (t.y.size() >= 3) {
    const auto cv = surrogate::cross_validate(spec, t.X, t.y, o.folds, o.seed);
    m.set_cross_validation(cv.to_json());
  }
  campaign::CampaignStore store(o.db);
  std::int64_t id = 0;
  {
    auto tx = store.transaction();
    id = surrogate::save_model(store, m, t.campaign_id, campaign::utc_now());
    tx.commit();
  }
  fmt::print("surrogate {}: {} ({}) of {} on {}\n", id, o.kind, spec.kind == surrogate::ModelKind::Gp ? o.kernel : "full quadratic",
             m.response(), fmt::join(m.inputs(), ", "));
  fmt::print("  trained on {} finished case(s) of campaign '{}'{}; training set sha256 {}\n", t.y.size(), o.campaign,
             t.skipped ? fmt::format(" ({} without a finite {} left out)", t.skipped, m.response()) : "",
             m.training_hash().substr(0, 16));
  fmt::print("  {}\n", fmt_cv(m.cross_validation()));
  fmt::print("  hyper-parameters: {}\n", m.hyper_json().dump());
  fmt::print("  stored in {} table surrogate, model_id = {}", o.db, id);
  if (!o.out.empty()) {
    write_text(o.out, m.to_json().dump(1) + "\n");
    fmt::print("; also written to {}", o.out);
  }
  fmt::print("\n");
  if (!o.no_sobol) print_sobol(m);
}

struct PredictOpts {
  std::string db;
  std::string model;
  std::vector<std::string> at;
  bool json_out = false;
};

void run_predict(const PredictOpts& o) {
  const Surrogate m = surrogate::load_model(o.db, o.model);
  if (o.at.empty()) throw Error("surrogate predict: give --at \"laser.power_W=150,laser.speed_m_per_s=0.8\" (repeatable)");
  Eigen::MatrixXd X(static_cast<Eigen::Index>(o.at.size()), static_cast<Eigen::Index>(m.inputs().size()));
  for (std::size_t i = 0; i < o.at.size(); ++i) X.row(static_cast<Eigen::Index>(i)) = input_row(m, parse_assignments({o.at[i]}, "--at"), "--at");
  const auto p = m.predict(X);
  json out = json::array();
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    json at = json::object();
    bool inside = true;
    for (std::size_t k = 0; k < m.inputs().size(); ++k) {
      const auto c = static_cast<Eigen::Index>(k);
      at[m.inputs()[k]] = X(i, c);
      inside &= X(i, c) >= m.box().lower[c] && X(i, c) <= m.box().upper[c];
    }
    const double sd = std::sqrt(std::max(0.0, p.variance[i]));
    out.push_back({{"at", at}, {"response", m.response()}, {"mean", p.mean[i]}, {"sd", sd}, {"inside_training_box", inside}});
    if (!o.json_out)
      fmt::print("{} at {}: {:.6g} ± {:.3g} (1 sd; 95 % [{:.6g}, {:.6g}]){}\n", m.response(), at.dump(), p.mean[i], sd,
                 p.mean[i] - 1.96 * sd, p.mean[i] + 1.96 * sd, inside ? "" : "  -- outside the training box: extrapolation");
  }
  if (o.json_out) fmt::print("{}\n", out.dump(2));
}

struct MapOpts {
  std::string db, grid = "60x60", out, png, points;
  std::vector<std::string> models, at;
  std::vector<double> power, speed;
  double layer_m = 30e-6;
};

// --points, or with --png alone the points file the plot needs beside --out (empty: none).
std::string points_file(const MapOpts& o) {
  if (!o.points.empty() || o.png.empty()) return o.points;
  return fs::path(o.out).replace_extension(".points.csv").string();
}

void run_map(const MapOpts& o) {
  const std::string points = points_file(o);
  campaign::refuse_output_onto_database("--out", o.out, o.db);
  campaign::refuse_output_onto_database(o.points.empty() ? "--png (its points file)" : "--points", points, o.db);
  campaign::refuse_output_onto_database("--png", o.png, o.db);
  if (o.models.empty()) throw Error("surrogate map: give --model ID (repeatable: one per response, same inputs)");
  std::vector<Surrogate> ms;
  for (const auto& ref : o.models) ms.push_back(surrogate::load_model(o.db, ref));
  const auto fixed = parse_assignments(o.at, "--at");
  for (const auto& m : ms)
    for (const char* k : {kPower, kSpeed})
      if (std::find(m.inputs().begin(), m.inputs().end(), k) == m.inputs().end())
        throw Error(fmt::format("surrogate map: the model of {} has no input {} (its inputs: {}); a process map needs both {} and {}",
                                m.response(), k, fmt::join(m.inputs(), ", "), kPower, kSpeed));
  int np = 0, nv = 0;
  if (std::sscanf(o.grid.c_str(), "%dx%d", &np, &nv) != 2 || np < 2 || nv < 2 || np > 2000 || nv > 2000)
    throw Error(fmt::format("--grid '{}': expected POWERSxSPEEDS, e.g. 100x100 (2..2000 each)", o.grid));
  const auto range = [&](const std::vector<double>& given, const char* key, const char* option) {
    if (!given.empty()) {
      if (given.size() != 2 || !(given[1] > given[0])) throw Error(fmt::format("{}: expected LOW,HIGH with LOW < HIGH", option));
      return std::pair{given[0], given[1]};
    }
    const auto& m = ms.front();
    const auto k = std::find(m.inputs().begin(), m.inputs().end(), key) - m.inputs().begin();
    return std::pair{m.box().lower[k], m.box().upper[k]};
  };
  const auto [p0, p1] = range(o.power, kPower, "--power");
  const auto [v0, v1] = range(o.speed, kSpeed, "--speed");
  std::string csv = fmt::format("{},{}", kPower, kSpeed);
  for (const auto& m : ms) csv += fmt::format(",{},{}_sd", m.response(), m.response());
  csv += "\n";
  const Eigen::Index n = static_cast<Eigen::Index>(np) * nv;
  std::vector<Eigen::VectorXd> mean, sd;
  Eigen::MatrixXd PV(n, 2);
  for (int i = 0; i < np; ++i)
    for (int j = 0; j < nv; ++j)
      PV.row(static_cast<Eigen::Index>(i) * nv + j) << p0 + (p1 - p0) * i / (np - 1), v0 + (v1 - v0) * j / (nv - 1);
  for (const auto& m : ms) {
    Eigen::MatrixXd X(n, static_cast<Eigen::Index>(m.inputs().size()));
    auto values = fixed;
    for (Eigen::Index r = 0; r < n; ++r) {
      values[kPower] = PV(r, 0);
      values[kSpeed] = PV(r, 1);
      X.row(r) = input_row(m, values, "--at");
    }
    const auto p = m.predict(X);
    mean.push_back(p.mean);
    sd.push_back(p.variance.cwiseMax(0.0).cwiseSqrt());
  }
  for (Eigen::Index r = 0; r < n; ++r) {
    csv += fmt::format("{},{}", PV(r, 0), PV(r, 1));
    for (std::size_t k = 0; k < ms.size(); ++k) csv += fmt::format(",{},{}", mean[k][r], sd[k][r]);
    csv += "\n";
  }
  write_text(o.out, csv);
  fmt::print("map: {} x {} grid, power {:g}..{:g} W, speed {:g}..{:g} m/s, {} response(s) -> {}\n", np, nv, p0, p1, v0, v1, ms.size(),
             o.out);

  if (!points.empty()) {
    // The simulated cases behind the first model, with the regime the solver reported.
    const auto& m = ms.front();
    std::vector<std::string> regimes(static_cast<std::size_t>(m.training_y().size()));
    if (!o.db.empty() && o.models.front().find_first_not_of("0123456789") == std::string::npos) {
      campaign::ResultsReader rd(o.db);
      if (const auto campaign = rd.surrogate_campaign(static_cast<std::int64_t>(std::stoll(o.models.front())))) {
        const auto t = surrogate::load_training_set(rd, *campaign, m.inputs(), m.response());
        for (Eigen::Index i = 0; i < t.X.rows(); ++i)
          for (Eigen::Index q = 0; q < m.training_x().rows(); ++q)
            if (t.X.row(i) == m.training_x().row(q)) regimes[static_cast<std::size_t>(q)] = t.regimes[static_cast<std::size_t>(i)];
      }
    }
    std::string pts = fmt::format("{},{},regime\n", fmt::join(m.inputs(), ","), m.response());
    for (Eigen::Index q = 0; q < m.training_x().rows(); ++q) {
      for (Eigen::Index c = 0; c < m.training_x().cols(); ++c) pts += fmt::format("{},", m.training_x()(q, c));
      pts += fmt::format("{},{}\n", m.training_y()[q], regimes[static_cast<std::size_t>(q)]);
    }
    write_text(points, pts);
    fmt::print("simulated points: {} -> {}\n", m.training_x().rows(), points);
  }
  if (!o.png.empty()) {
    const auto out = campaign::capture_output({"/usr/bin/python3", process_map_script().string(), o.out, "--out", o.png, "--points",
                                               points, "--layer-m", fmt::format("{}", o.layer_m)},
                                              300.0);
    fmt::print("process map: {}\n", o.png);
    (void)out;
  }
}

}  // namespace

void register_surrogate(CLI::App& app) {
  auto* sur = app.add_subcommand("surrogate", "Fit a surrogate (GP or quadratic) on a campaign's results, predict, map power x speed");
  sur->require_subcommand(1);

  auto f = std::make_shared<FitOpts>();
  auto* fit = sur->add_subcommand("fit", "Fit on a campaign's finished cases, cross-validate, store in the database (table surrogate)");
  fit->add_option("--db", f->db, "results database")->required();
  fit->add_option("--campaign", f->campaign, "campaign whose finished cases train the model")->required();
  fit->add_option("--inputs", f->inputs, "dotted scene keys (or results columns), e.g. laser.power_W,laser.speed_m_per_s")
      ->required()->delimiter(',');
  fit->add_option("--response", f->response, "summary quantity (melt_pool.depth_m) or results column (melt_depth_m)")->required();
  one_of(fit->add_option("--kind", f->kind, "gp | quadratic"), {"gp", "quadratic"});
  one_of(fit->add_option("--kernel", f->kernel, "GP kernel: matern52 | squared_exponential"), {"matern52", "squared_exponential"});
  whole_number(fit->add_option("--folds", f->folds, "k of the k-fold cross-validation (clamped to the number of cases)"), 2, 1000);
  fit->add_option("--seed", f->seed, "seed of the hyper-parameter restarts and the CV folds");
  fit->add_option("--out", f->out, "also write the model as JSON to this file");
  fit->add_flag("--no-sobol", f->no_sobol, "skip the Sobol' sensitivity table");
  fit->callback([f] { run_fit(*f); });

  auto p = std::make_shared<PredictOpts>();
  auto* pr = sur->add_subcommand("predict", "Predict mean and sd at points");
  pr->add_option("--db", p->db, "results database (with a model id)");
  pr->add_option("--model", p->model, "model id in the database, or a model JSON file")->required();
  pr->add_option("--at", p->at, "point as key=value,key=value (repeatable)")->required();
  pr->add_flag("--json", p->json_out, "print JSON");
  pr->callback([p] { run_predict(*p); });

  auto m = std::make_shared<MapOpts>();
  auto* mp = sur->add_subcommand("map", "Predict a power x speed grid to CSV (mean and sd per model); --png draws the process map");
  mp->add_option("--db", m->db, "results database (with model ids)");
  mp->add_option("--model", m->models, "model id or JSON file (repeatable; a depth and a width model give the keyhole boundary)")
      ->required();
  mp->add_option("--grid", m->grid, "POWERSxSPEEDS grid points, e.g. 100x100");
  mp->add_option("--power", m->power, "LOW,HIGH power range [W] (default: the training range)")->delimiter(',');
  mp->add_option("--speed", m->speed, "LOW,HIGH speed range [m/s] (default: the training range)")->delimiter(',');
  mp->add_option("--at", m->at, "values of the models' other inputs, key=value,...");
  mp->add_option("--out", m->out, "grid CSV to write")->required();
  mp->add_option("--points", m->points, "also write the simulated training points (with regimes) to this CSV");
  mp->add_option("--png", m->png, "draw the process map with scripts/process_map.py into this PNG");
  mp->add_option("--layer-m", m->layer_m, "powder layer thickness for the lack-of-fusion boundary [m] (default 30e-6)");
  mp->callback([m] { run_map(*m); });
}

}  // namespace lpbf::app
