#include "campaign/accuracy_report.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "campaign/richardson.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

using nlohmann::json;

namespace {

json::json_pointer pointer_of(const std::string& dotted) {
  std::string p = fmt::format("/{}", dotted);
  for (auto& c : p)
    if (c == '.') c = '/';
  return json::json_pointer(p);
}

std::optional<double> number(const json& j, const std::string& key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nullopt;
  return j[key].get<double>();
}

json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

}  // namespace

json relative_error(const json& x, const json& ref) {
  if (!x.is_number() || !ref.is_number()) return nullptr;
  const double a = x.get<double>(), b = ref.get<double>();
  if (b == 0.0) return a == 0.0 ? json(0.0) : json(nullptr);
  return (a - b) / std::abs(b);
}

json accuracy_case_rows(ResultsReader& rd, const std::string& campaign, const std::vector<std::string>& extra) {
  std::vector<std::string> quantities = accuracy_quantities();
  for (const auto& q : extra)
    if (std::find(quantities.begin(), quantities.end(), q) == quantities.end()) quantities.push_back(q);
  json rows = json::array();
  bool any = false;
  for (const auto& c : rd.study_cases(campaign)) {
    any = true;
    const json& point = c.point;
    const auto physics = point.at("physics.enable").get<std::vector<std::string>>();
    const Rung* rung = rung_of(physics);
    if (!rung) throw Error(fmt::format("campaign '{}': point with physics.enable = {} is not a rung of the ladder", campaign, point["physics.enable"].dump()));
    json row = {{"rung", rung->number},
                {"physics", physics},
                {"spacing_m", rung->number == 0 ? json(nullptr) : point.at("numerics.spacing_m")},
                {"case_id", c.case_id},
                {"point", point}};
    const bool has_result = c.result_status.has_value();
    row["status"] = has_result ? *c.result_status : c.latest_attempt_status ? *c.latest_attempt_status : "not run";
    if (c.reason) row["reason"] = *c.reason;
    const json& summary = c.summary;
    const bool ok = has_result && row["status"] == "ok";
    row["wall_s"] = has_result && c.wall_s ? json(*c.wall_s) : json(nullptr);
    row["cpu_s"] = has_result && c.cpu_s ? json(*c.cpu_s) : json(nullptr);
    row["peak_rss_kb"] = has_result && c.max_rss_kB ? json(*c.max_rss_kB) : json(nullptr);
    for (const char* k : {"particles", "steps"})
      row[k] = has_result && summary.contains("counts") && summary["counts"].contains(k) ? summary["counts"][k] : json(nullptr);
    row["per_module_s"] = has_result && summary.contains("/timing/per_module_s"_json_pointer)
                              ? summary["timing"]["per_module_s"]
                              : json(nullptr);
    json values = json::object();
    for (const auto& q : quantities) {
      const auto ptr = pointer_of(q);
      values[q] = ok && summary.contains(ptr) && summary[ptr].is_number() ? summary[ptr] : json(nullptr);
    }
    row["values"] = values;
    rows.push_back(row);
  }
  if (!any) throw Error(fmt::format("{}: no campaign '{}' with points (run the study first)", rd.path(), campaign));
  return rows;
}

namespace {

const json* find_row(const json& rows, int rung, const json& spacing) {
  for (const auto& r : rows)
    if (r["rung"] == rung && (rung == 0 || r["spacing_m"] == spacing)) return &r;
  return nullptr;
}

json convergence_of(const json& rows, const Rung& rung, const std::vector<double>& spacings_desc) {
  const std::size_t n = spacings_desc.size();
  const double h[3] = {spacings_desc[n - 1], spacings_desc[n - 2], spacings_desc[n - 3]};
  json out = {{"rung", rung.number}, {"spacings_m", {h[0], h[1], h[2]}}, {"quantities", json::object()}};
  for (const auto& q : accuracy_quantities()) {
    std::optional<double> f[3];
    json vals = json::array();
    for (int i = 0; i < 3; ++i) {
      const json* r = find_row(rows, rung.number, h[i]);
      if (r) f[i] = number((*r)["values"], q);
      vals.push_back(opt(f[i]));
    }
    const Convergence c = richardson(h, f);
    json e = {{"values", vals},
              {"behaviour", c.behaviour},
              {"order", opt(c.order)},
              {"extrapolated", opt(c.extrapolated)},
              {"gci_fine", opt(c.gci_fine)}};
    e["finest_error_vs_extrapolated"] = c.extrapolated ? relative_error(vals[0], *c.extrapolated) : json(nullptr);
    out["quantities"][q] = e;
  }
  return out;
}

}  // namespace

std::string report_cell(const json& v, const char* spec, double scale) {
  if (!v.is_number()) return "-";
  return fmt::format(fmt::runtime(spec), scale * v.get<double>());
}

const std::vector<std::string>& accuracy_quantities() {
  static const std::vector<std::string> q = {"melt_pool.width_m",      "melt_pool.depth_m",
                                             "melt_pool.length_m",     "melt_pool.max_T_K",
                                             "cooling_rate_K_per_s.median", "phases.melted.alpha_ms"};
  return q;
}

json accuracy_report(ResultsReader& rd, const StudyRequest& req) {
  const std::string name = study_campaign_name(req);
  json rows = accuracy_case_rows(rd, name);
  for (auto& r : rows) r.erase("point");
  // Reference: the finest spacing of the fullest rung asked for.
  const Rung& top = ladder_rung(req.rungs.back());
  const json ref_spacing = top.number == 0 ? json(nullptr) : json(req.spacings_m.back());
  const json* ref = find_row(rows, top.number, ref_spacing);
  if (!ref) throw Error(fmt::format("campaign '{}': the reference case (rung {}, p = {}) is not among its points", name, top.number, ref_spacing.dump()));
  json reference = {{"rung", top.number},     {"spacing_m", ref_spacing}, {"physics", (*ref)["physics"]},
                    {"case_id", (*ref)["case_id"]}, {"status", (*ref)["status"]}, {"values", (*ref)["values"]}};
  for (auto& r : rows) {
    json err = json::object();
    for (const auto& q : accuracy_quantities()) err[q] = relative_error(r["values"][q], reference["values"][q]);
    r["error"] = err;
  }
  json conv = json::array();
  if (req.spacings_m.size() >= 3)
    for (int n : req.rungs)
      if (n > 0) conv.push_back(convergence_of(rows, ladder_rung(n), req.spacings_m));
  json rep = study_report_head(rd.path(), name, req);
  rep.update({{"error_definition", "signed relative error (x - x_ref) / |x_ref| against the reference"},
              {"reference", reference},
              {"rows", rows},
              {"convergence", conv},
              {"convergence_method",
               "observed order p and Richardson extrapolation over the three finest spacings (Celik et al. 2008, "
               "J. Fluids Eng. 130, 078001; GCI with safety factor 1.25)"}});
  return rep;
}

json study_report_head(const std::string& db, const std::string& campaign, const StudyRequest& req) {
  json unavailable = json::array();
  for (const auto& r : fidelity_ladder())
    if (const auto why = rung_unavailable(r); !why.empty()) unavailable.push_back({{"rung", r.number}, {"reason", why}});
  return {{"study", "accuracy"}, {"campaign", campaign}, {"db", db}, {"scene", req.scene_file.string()}, {"unavailable_rungs", unavailable}};
}

std::string csv_cell(const json& v) { return v.is_null() ? std::string() : v.is_string() ? v.get<std::string>() : v.dump(); }

std::string csv_row_head(const json& r) {
  return fmt::format("{},{},{},{}", r["rung"].get<int>(), csv_cell(r["spacing_m"]),
                     fmt::join(r["physics"].get<std::vector<std::string>>(), "+"), csv_cell(r["status"]));
}

std::string unavailable_rungs_text(const json& rep) {
  std::string out;
  for (const auto& u : rep["unavailable_rungs"])
    out += fmt::format("rung {}: not available ({})\n", u["rung"].get<int>(), u["reason"].get<std::string>());
  return out;
}

std::string format_accuracy_table(const json& rep) {
  const auto& ref = rep["reference"];
  std::string out = fmt::format("accuracy study '{}' ({})\nreference: rung {} at {} (case {}, {})\n", rep["campaign"].get<std::string>(),
                                rep["db"].get<std::string>(), ref["rung"].get<int>(),
                                ref["spacing_m"].is_number() ? fmt::format("p = {:g} um", 1e6 * ref["spacing_m"].get<double>()) : "no spacing",
                                ref["case_id"].get<std::string>().substr(0, 12), ref["status"].get<std::string>());
  const std::vector<std::pair<std::string, std::string>> q = {
      {"melt_pool.width_m", "width"},        {"melt_pool.depth_m", "depth"}, {"melt_pool.length_m", "length"},
      {"melt_pool.max_T_K", "max_T"}, {"cooling_rate_K_per_s.median", "cool_med"}, {"phases.melted.alpha_ms", "alpha_ms"}};
  const auto& rv = ref["values"];
  out += fmt::format("  reference values: width {} um, depth {} um, length {} um, max_T {} K, cooling median {} K/s, alpha_ms {}\n",
                     report_cell(rv["melt_pool.width_m"], "{:.1f}", 1e6), report_cell(rv["melt_pool.depth_m"], "{:.1f}", 1e6),
                     report_cell(rv["melt_pool.length_m"], "{:.1f}", 1e6), report_cell(rv["melt_pool.max_T_K"], "{:.0f}"),
                     report_cell(rv["cooling_rate_K_per_s.median"], "{:.3e}"), report_cell(rv["phases.melted.alpha_ms"], "{:.3f}"));
  out += fmt::format("{:>4} {:>6} {:>9} {:>9} {:>8} {:>9} {:>6}", "rung", "p[um]", "wall[s]", "cpu[s]", "RSS[MB]", "particles", "steps");
  for (const auto& [k, label] : q) out += fmt::format(" {:>9}", label);
  out += "  (relative error vs reference)\n";
  for (const auto& r : rep["rows"]) {
    out += fmt::format("{:>4} {:>6} {:>9} {:>9} {:>8} {:>9} {:>6}", r["rung"].get<int>(),
                       report_cell(r["spacing_m"], "{:g}", 1e6), report_cell(r["wall_s"], "{:.2f}"), report_cell(r["cpu_s"], "{:.2f}"),
                       report_cell(r["peak_rss_kb"], "{:.0f}", 1.0 / 1024.0),
                       r["particles"].is_number() ? fmt::format("{}", r["particles"].get<long long>()) : "-",
                       r["steps"].is_number() ? fmt::format("{}", r["steps"].get<long long>()) : "-");
    for (const auto& [k, label] : q) {
      const auto& e = r["error"][k];
      out += fmt::format(" {:>9}", e.is_number() ? fmt::format("{:+.1f}%", 100.0 * e.get<double>()) : "-");
    }
    if (r["status"] != "ok") out += fmt::format("  {}", r["status"].get<std::string>());
    out += "\n";
  }
  for (const auto& c : rep["convergence"]) {
    out += fmt::format("convergence, rung {} over p = {} um (observed order p, Richardson extrapolation, GCI):\n", c["rung"].get<int>(),
                       fmt::format("{:g}, {:g}, {:g}", 1e6 * c["spacings_m"][2].get<double>(), 1e6 * c["spacings_m"][1].get<double>(),
                                   1e6 * c["spacings_m"][0].get<double>()));
    for (const auto& [k, label] : q) {
      const auto& e = c["quantities"][k];
      out += fmt::format("  {:<28} {:<11}", k, e["behaviour"].get<std::string>());
      if (e["order"].is_number()) out += fmt::format(" p = {:.2f}", e["order"].get<double>());
      if (e["extrapolated"].is_number())
        out += fmt::format("  extrapolated {:.4g} (finest {:+.1f}%, GCI {:.1f}%)", e["extrapolated"].get<double>(),
                           100.0 * e["finest_error_vs_extrapolated"].get<double>(), 100.0 * e["gci_fine"].get<double>());
      out += "\n";
    }
  }
  return out + unavailable_rungs_text(rep);
}

std::string format_accuracy_csv(const json& rep) {
  std::string out = "rung,spacing_m,physics,status,wall_s,cpu_s,peak_rss_kb,particles,steps";
  for (const auto& q : accuracy_quantities()) out += fmt::format(",{}", q);
  for (const auto& q : accuracy_quantities()) out += fmt::format(",error.{}", q);
  out += "\n";
  const auto v = csv_cell;
  for (const auto& r : rep["rows"]) {
    out += fmt::format("{},{},{},{},{},{}", csv_row_head(r), v(r["wall_s"]), v(r["cpu_s"]), v(r["peak_rss_kb"]),
                       v(r["particles"]), v(r["steps"]));
    for (const auto& q : accuracy_quantities()) out += fmt::format(",{}", v(r["values"][q]));
    for (const auto& q : accuracy_quantities()) out += fmt::format(",{}", v(r["error"][q]));
    out += "\n";
  }
  return out;
}

}  // namespace lpbf::campaign
