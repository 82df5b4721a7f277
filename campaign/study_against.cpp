#include "campaign/study_against.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "campaign/accuracy_report.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string set_key(const std::string& kv) {
  std::string k = kv.substr(0, kv.find('='));
  const auto b = k.find_first_not_of(" \t"), e = k.find_last_not_of(" \t");
  return b == std::string::npos ? std::string{} : k.substr(b, e - b + 1);
}

// A `set` of a key that a data column sets per row would be overridden without a word.
void refuse_set_of_inputs(const calibrate::CalibrationSpec& spec, const std::vector<std::string>& sets, const std::string& origin) {
  for (const auto& kv : sets)
    for (const auto& in : spec.inputs)
      if (set_key(kv) == in.key)
        throw Error(fmt::format("{}: '{}' sets {}, which column '{}' of the data sets row by row ({}:{}, calibration.input); "
                                "drop one of them",
                                origin, kv, in.key, in.column, spec.file.string(), in.line));
}

// Identifies a case of the study: rung, spacing (none for rung 0) and the row's scene settings.
std::string case_key(int rung, const json& spacing, const std::vector<std::pair<std::string, double>>& settings) {
  std::string k = fmt::format("{}|{}|", rung, rung == 0 || spacing.is_null() ? std::string() : fmt::format("{}", spacing.get<double>()));
  for (const auto& [key, v] : settings) k += fmt::format("{}={};", key, v);
  return k;
}

json mean_or_null(double sum, int n) { return n > 0 ? json(sum / n) : json(nullptr); }

}  // namespace

MeasuredStudy load_measured_study(const fs::path& data_toml, StudyRequest& req) {
  MeasuredStudy m;
  m.spec = calibrate::load_measurement_map(data_toml);
  m.table = calibrate::MeasuredTable::read_csv(m.spec.data);
  m.problem = calibrate::build_problem(m.spec, m.table);
  for (const auto& o : m.problem.observations)
    if (o.measured == 0.0) {
      const auto& t = m.spec.targets[o.target];
      throw Error(fmt::format("{}:{}: column '{}' is 0, which has no relative error (leave the cell empty if it was not measured)",
                              m.table.source(), m.problem.rows[o.row].line, t.column));
    }
  refuse_set_of_inputs(m.spec, m.spec.set, fmt::format("{}: [calibration] set", data_toml.string()));
  refuse_set_of_inputs(m.spec, req.sets, "--set");
  req.sets.insert(req.sets.begin(), m.spec.set.begin(), m.spec.set.end());
  req.row_settings.clear();
  for (const auto& row : m.problem.rows) req.row_settings.push_back(row.settings);
  req.rows_label = m.spec.name;  // [calibration] name, default the file's stem
  return m;
}

json against_report(ResultsReader& rd, const StudyRequest& req, const MeasuredStudy& m) {
  const auto& spec = m.spec;
  const auto& problem = m.problem;
  const std::string name = study_campaign_name(req);
  std::vector<std::string> target_quantities, quantities = accuracy_quantities();
  for (const auto& t : spec.targets) {
    target_quantities.push_back(t.quantity);
    if (std::find(quantities.begin(), quantities.end(), t.quantity) == quantities.end()) quantities.push_back(t.quantity);
  }
  const json cases = accuracy_case_rows(rd, name, target_quantities);
  std::map<std::string, const json*> by_key;
  for (const auto& c : cases) {
    std::vector<std::pair<std::string, double>> settings;
    for (const auto& in : spec.inputs)
      if (c["point"].contains(in.key) && c["point"][in.key].is_number()) settings.emplace_back(in.key, c["point"][in.key].get<double>());
    by_key[case_key(c["rung"], c["spacing_m"], settings)] = &c;
  }
  const auto find_case = [&](int rung, const json& spacing, std::size_t row) -> const json& {
    const auto it = by_key.find(case_key(rung, spacing, problem.rows[row].settings));
    if (it == by_key.end())
      throw Error(fmt::format("campaign '{}': no case for rung {}{} at {}:{} (run the study without --report-only)", name, rung,
                              spacing.is_number() ? fmt::format(", p = {:g} um", 1e6 * spacing.get<double>()) : "", m.table.source(),
                              problem.rows[row].line));
    return *it->second;
  };

  // measured[row][target], SI; null where the cell is empty.
  std::vector<std::vector<json>> measured(problem.rows.size(), std::vector<json>(spec.targets.size()));
  for (const auto& o : problem.observations) measured[o.row][o.target] = o.measured;
  std::vector<int> rows_empty(spec.targets.size(), 0);
  json empty_targets = json::array();
  for (const auto& e : problem.empty_targets) {
    empty_targets.push_back({{"line", e.line}, {"columns", e.columns}, {"row_skipped", e.row_skipped}});
    for (std::size_t t = 0; t < spec.targets.size(); ++t)
      rows_empty[t] += std::count(e.columns.begin(), e.columns.end(), spec.targets[t].column) > 0 ? 1 : 0;
  }

  const Rung& top = ladder_rung(req.rungs.back());
  const json ref_spacing = top.number == 0 ? json(nullptr) : json(req.spacings_m.back());
  json rows = json::array();
  for (int n : req.rungs) {
    const Rung& rung = ladder_rung(n);
    const std::vector<json> spacings = n == 0 ? std::vector<json>{nullptr} : std::vector<json>(req.spacings_m.begin(), req.spacings_m.end());
    for (const json& p : spacings) {
      json data_rows = json::array();
      double wall = 0, cpu = 0, steps = 0;
      int n_wall = 0, n_cpu = 0, n_steps = 0, ok = 0;
      json rss = nullptr, particles = nullptr;
      std::map<std::string, std::pair<double, int>> ref_err;  // quantity -> (sum |e|, n)
      std::vector<double> abs_sum(spec.targets.size(), 0.0), signed_sum(spec.targets.size(), 0.0);
      std::vector<int> used(spec.targets.size(), 0), no_value(spec.targets.size(), 0);
      for (std::size_t i = 0; i < problem.rows.size(); ++i) {
        const json& c = find_case(n, p, i);
        const json& ref = find_case(top.number, ref_spacing, i);
        json settings = json::object();
        for (const auto& [key, v] : problem.rows[i].settings) settings[key] = v;
        json d = {{"line", problem.rows[i].line}, {"settings", settings}, {"case_id", c["case_id"]}, {"status", c["status"]},
                  {"wall_s", c["wall_s"]}, {"cpu_s", c["cpu_s"]}, {"values", json::object()}, {"error", json::object()},
                  {"measured", json::object()}, {"measured_error", json::object()}};
        if (c.contains("reason")) d["reason"] = c["reason"];
        ok += c["status"] == "ok" ? 1 : 0;
        if (c["wall_s"].is_number()) wall += c["wall_s"].get<double>(), ++n_wall;
        if (c["cpu_s"].is_number()) cpu += c["cpu_s"].get<double>(), ++n_cpu;
        if (c["steps"].is_number()) steps += c["steps"].get<double>(), ++n_steps;
        if (c["peak_rss_kb"].is_number() && (rss.is_null() || c["peak_rss_kb"] > rss)) rss = c["peak_rss_kb"];
        if (c["particles"].is_number() && (particles.is_null() || c["particles"] > particles)) particles = c["particles"];
        for (const auto& q : quantities) {
          d["values"][q] = c["values"][q];
          d["error"][q] = relative_error(c["values"][q], ref["values"][q]);
          if (d["error"][q].is_number()) {
            ref_err[q].first += std::abs(d["error"][q].get<double>());
            ++ref_err[q].second;
          }
        }
        for (std::size_t t = 0; t < spec.targets.size(); ++t) {
          const auto& col = spec.targets[t].column;
          d["measured"][col] = measured[i][t];
          d["measured_error"][col] = measured[i][t].is_null() ? json(nullptr) : relative_error(c["values"][spec.targets[t].quantity], measured[i][t]);
          if (measured[i][t].is_null()) continue;
          if (!d["measured_error"][col].is_number()) {
            ++no_value[t];
            continue;
          }
          const double e = d["measured_error"][col].get<double>();
          abs_sum[t] += std::abs(e);
          signed_sum[t] += e;
          ++used[t];
        }
        data_rows.push_back(std::move(d));
      }
      json err = json::object();
      for (const auto& q : quantities) err[q] = mean_or_null(ref_err[q].first, ref_err[q].second);
      json against = json::array();
      for (std::size_t t = 0; t < spec.targets.size(); ++t)
        against.push_back({{"column", spec.targets[t].column},
                           {"quantity", spec.targets[t].quantity},
                           {"mean_rel_error", mean_or_null(abs_sum[t], used[t])},
                           {"mean_signed_rel_error", mean_or_null(signed_sum[t], used[t])},
                           {"rows_used", used[t]},
                           {"rows_empty", rows_empty[t]},
                           {"rows_no_value", no_value[t]}});
      const int total = static_cast<int>(problem.rows.size());
      rows.push_back({{"rung", n},
                      {"physics", rung.physics},
                      {"spacing_m", p},
                      {"cases", total},
                      {"cases_ok", ok},
                      {"status", ok == total ? std::string("ok") : fmt::format("{} of {} cases not ok", total - ok, total)},
                      {"wall_s", mean_or_null(wall, n_wall)},
                      {"wall_s_total", n_wall ? json(wall) : json(nullptr)},
                      {"cpu_s", mean_or_null(cpu, n_cpu)},
                      {"peak_rss_kb", rss},
                      {"particles", particles},
                      {"steps", mean_or_null(steps, n_steps)},
                      {"error_vs_reference", err},
                      {"measured_error", against},
                      {"data_rows", data_rows}});
    }
  }

  json inputs = json::array(), targets = json::array();
  for (const auto& in : spec.inputs) inputs.push_back({{"column", in.column}, {"key", in.key}, {"scale", in.scale}});
  for (const auto& t : spec.targets) targets.push_back({{"column", t.column}, {"quantity", t.quantity}, {"scale", t.scale}});
  json rep = study_report_head(rd.path(), name, req);
  rep.update({{"set", req.sets},
          {"against",
           {{"file", spec.file.string()},
            {"data", fs::path(m.table.source()).lexically_normal().string()},
            {"rows_in_file", m.table.rows()},
            {"rows", problem.rows.size()},
            {"filtered_out", problem.filtered_out},
            {"empty_targets", empty_targets},
            {"inputs", inputs},
            {"targets", targets}}},
          {"error_definition",
           "error_vs_reference: mean over the measured rows of |x - x_ref| / |x_ref|, x_ref the reference case of the same row"},
          {"measured_error_definition",
           "mean over the rows with a measured value of |sim - measured| / |measured| (signed: without the bars); rows_empty: "
           "rows whose measured cell is empty (not compared), rows_no_value: measured rows whose case has no value"},
          {"reference", {{"rung", top.number}, {"spacing_m", ref_spacing}, {"physics", top.physics}}},
          {"quantities", quantities},
          {"rows", rows}});
  return rep;
}

namespace {

std::string percent(const json& v) { return v.is_number() ? fmt::format("{:.1f}%", 100.0 * v.get<double>()) : "-"; }

std::string spacing_text(const json& p) { return report_cell(p, "{:g}", 1e6); }

}  // namespace

std::string format_against_table(const json& rep) {
  const auto& a = rep["against"];
  const auto& ref = rep["reference"];
  std::string out = fmt::format("accuracy study '{}' ({})\nagainst {}: {} measured row(s) of {}", rep["campaign"].get<std::string>(),
                                rep["db"].get<std::string>(), a["file"].get<std::string>(), a["rows"].get<int>(),
                                a["data"].get<std::string>());
  if (!a["filtered_out"].empty()) out += fmt::format(" ({} left out by [[calibration.filter]])", a["filtered_out"].size());
  out += "\n";
  for (const auto& e : a["empty_targets"])
    out += fmt::format("  line {}: empty measured cell in {}: {}\n", e["line"].get<int>(),
                       fmt::join(e["columns"].get<std::vector<std::string>>(), ", "),
                       e["row_skipped"].get<bool>() ? "row skipped (nothing measured)" : "not compared there");
  if (!rep["set"].empty()) out += fmt::format("  scene overrides: {}\n", fmt::join(rep["set"].get<std::vector<std::string>>(), " "));
  out += fmt::format("reference: rung {} at {}, per measured row\n", ref["rung"].get<int>(),
                     ref["spacing_m"].is_number() ? fmt::format("p = {:g} um", 1e6 * ref["spacing_m"].get<double>()) : "no spacing");
  const std::vector<std::pair<std::string, std::string>> q = {
      {"melt_pool.width_m", "width"},        {"melt_pool.depth_m", "depth"}, {"melt_pool.length_m", "length"},
      {"melt_pool.max_T_K", "max_T"}, {"cooling_rate_K_per_s.median", "cool_med"}, {"phases.melted.alpha_ms", "alpha_ms"}};
  out += fmt::format("{:>4} {:>6} {:>5} {:>11} {:>9} {:>10} {:>8} {:>9} {:>7}", "rung", "p[um]", "cases", "wall/case[s]", "wall[s]",
                     "cpu/case[s]", "RSS[MB]", "particles", "steps");
  for (const auto& [k, label] : q) out += fmt::format(" {:>9}", label);
  out += "  (mean |relative error| vs reference)\n";
  for (const auto& r : rep["rows"]) {
    out += fmt::format("{:>4} {:>6} {:>5} {:>11} {:>9} {:>10} {:>8} {:>9} {:>7}", r["rung"].get<int>(), spacing_text(r["spacing_m"]),
                       r["cases"].get<int>(), report_cell(r["wall_s"], "{:.2f}"), report_cell(r["wall_s_total"], "{:.1f}"),
                       report_cell(r["cpu_s"], "{:.2f}"), report_cell(r["peak_rss_kb"], "{:.0f}", 1.0 / 1024.0),
                       report_cell(r["particles"], "{:.0f}"), report_cell(r["steps"], "{:.0f}"));
    for (const auto& [k, label] : q) out += fmt::format(" {:>9}", percent(r["error_vs_reference"][k]));
    if (r["status"] != "ok") out += fmt::format("  {}", r["status"].get<std::string>());
    out += "\n";
  }
  out += "against the measurements: mean |sim - measured| / measured over the measured rows (n compared";
  out += ", e empty cells skipped, x rows without a simulated value)\n";
  out += fmt::format("{:>4} {:>6}", "rung", "p[um]");
  std::vector<std::size_t> widths;
  for (const auto& t : a["targets"]) {
    const std::string head = fmt::format("{} -> {}", t["column"].get<std::string>(), t["quantity"].get<std::string>());
    widths.push_back(std::max<std::size_t>(head.size(), 24));
    out += fmt::format("  {:>{}}", head, widths.back());
  }
  out += "\n";
  for (const auto& r : rep["rows"]) {
    out += fmt::format("{:>4} {:>6}", r["rung"].get<int>(), spacing_text(r["spacing_m"]));
    for (std::size_t t = 0; t < r["measured_error"].size(); ++t) {
      const auto& e = r["measured_error"][t];
      std::string c = fmt::format("{} (bias {}) n={}", percent(e["mean_rel_error"]), percent(e["mean_signed_rel_error"]),
                                  e["rows_used"].get<int>());
      if (e["rows_empty"].get<int>()) c += fmt::format(" e={}", e["rows_empty"].get<int>());
      if (e["rows_no_value"].get<int>()) c += fmt::format(" x={}", e["rows_no_value"].get<int>());
      out += fmt::format("  {:>{}}", c, widths[t]);
    }
    out += "\n";
  }
  return out + unavailable_rungs_text(rep);
}

std::string format_against_csv(const json& rep) {
  std::string out = "rung,spacing_m,physics,status,cases,cases_ok,wall_s,wall_s_total,cpu_s,peak_rss_kb,particles,steps";
  for (const auto& q : rep["quantities"]) out += fmt::format(",error_vs_reference.{}", q.get<std::string>());
  for (const auto& t : rep["against"]["targets"]) {
    const auto c = t["column"].get<std::string>();
    out += fmt::format(",measured_error.{0},measured_signed_error.{0},rows_used.{0},rows_empty.{0},rows_no_value.{0}", c);
  }
  out += "\n";
  const auto v = csv_cell;
  for (const auto& r : rep["rows"]) {
    out += fmt::format("{},{},{},{},{},{},{},{},{}", csv_row_head(r), v(r["cases"]), v(r["cases_ok"]), v(r["wall_s"]),
                       v(r["wall_s_total"]), v(r["cpu_s"]), v(r["peak_rss_kb"]), v(r["particles"]), v(r["steps"]));
    for (const auto& q : rep["quantities"]) out += fmt::format(",{}", v(r["error_vs_reference"][q.get<std::string>()]));
    for (const auto& e : r["measured_error"])
      out += fmt::format(",{},{},{},{},{}", v(e["mean_rel_error"]), v(e["mean_signed_rel_error"]), v(e["rows_used"]),
                         v(e["rows_empty"]), v(e["rows_no_value"]));
    out += "\n";
  }
  return out;
}

}  // namespace lpbf::campaign
