// The accuracy-vs-cost section: for each `lpbf study accuracy` campaign, the error of every
// (rung, spacing) against the study's reference over the wall time it cost.
#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/accuracy_report.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/report/html.hpp"
#include "campaign/report/sections.hpp"
#include "campaign/report/svg_plot.hpp"
#include "solver/base/error.hpp"

namespace lpbf::report {

using nlohmann::json;

namespace {

const std::vector<std::string> kCharted = {"melt_pool.depth_m", "melt_pool.width_m", "melt_pool.length_m"};

std::string spacing_text(const json& s) { return s.is_number() ? fmt::format("{:g} µm", 1e6 * s.get<double>()) : "-"; }

// The reference of the study (accuracy_report.cpp): the finest spacing of the fullest rung.
const json* reference_row(const json& rows) {
  const json* ref = nullptr;
  for (const auto& r : rows) {
    if (!ref || r["rung"].get<int>() > (*ref)["rung"].get<int>()) {
      ref = &r;
      continue;
    }
    if (r["rung"] == (*ref)["rung"] && r["spacing_m"].is_number() &&
        (!(*ref)["spacing_m"].is_number() || r["spacing_m"].get<double>() < (*ref)["spacing_m"].get<double>()))
      ref = &r;
  }
  return ref;
}

std::string one_study(campaign::Db& db, const std::string& name) {
  json rows;
  try {
    campaign::ResultsReader results(db);
    rows = campaign::accuracy_case_rows(results, name);
  } catch (const Error& e) {
    return absent(fmt::format("Accuracy study '{}': {}", name, e.what()));
  }
  const json* ref = reference_row(rows);
  if (!ref) return absent(fmt::format("Accuracy study '{}': no points.", name));
  std::string out = fmt::format("<h3>Accuracy study {}</h3><p>Reference: rung {} at p = {} (case <code>{}</code>, {}). Error = |x − x<sub>ref</sub>| / "
                                "|x<sub>ref</sub>| against it; cost = the case's wall time. The reference itself (zero error) is "
                                "not drawn on the log axis.</p><div class=\"row\">",
                                esc(name), (*ref)["rung"].get<int>(), spacing_text((*ref)["spacing_m"]),
                                esc((*ref)["case_id"].get<std::string>().substr(0, 12)), esc((*ref)["status"].get<std::string>()));
  static const std::array<Marker, 4> markers = {Marker::Diamond, Marker::Circle, Marker::Square, Marker::Triangle};
  static const std::array<const char*, 4> colours = {"#7b3294", "#2c7bb6", "#1a9641", "#d7191c"};
  for (const auto& q : kCharted) {
    std::map<int, std::vector<const json*>> by_rung;
    std::vector<double> cost, err;
    for (const auto& r : rows) {
      const json e = campaign::relative_error(r["values"][q], (*ref)["values"][q]);
      if (!r["wall_s"].is_number() || !e.is_number() || e.get<double>() == 0.0) continue;
      by_rung[r["rung"].get<int>()].push_back(&r);
      cost.push_back(r["wall_s"].get<double>());
      err.push_back(100.0 * std::abs(e.get<double>()));
    }
    if (cost.empty()) {
      out += absent(fmt::format("{}: no finished case other than the reference has a value.", q));
      continue;
    }
    Plot plot(axis_for("wall time per case [s]", cost, true, 0.08), axis_for("|relative error| [%]", err, true, 0.1),
              fmt::format("{}: accuracy vs cost", q), 440, 380);
    for (const auto& [rung, list] : by_rung) {
      std::vector<double> x, y;
      std::vector<std::string> tips;
      for (const json* r : list) {
        x.push_back((*r)["wall_s"].get<double>());
        y.push_back(100.0 * std::abs(campaign::relative_error((*r)["values"][q], (*ref)["values"][q]).get<double>()));
        tips.push_back(fmt::format("rung {}, p = {}: {:.3g} s, error {:.3g} %", rung, spacing_text((*r)["spacing_m"]), x.back(), y.back()));
      }
      const auto k = static_cast<std::size_t>(std::clamp(rung, 0, 3));
      plot.line(x, y, Style{colours[k], markers[k], 0, 1.0, true});
      plot.scatter(x, y, Style{colours[k], markers[k], 5.0}, fmt::format("rung {}", rung), {}, tips);
    }
    out += fmt::format("<figure>{}</figure>", plot.svg());
  }
  out += "</div>";
  Table t({"rung", "physics", "p", "status", "wall [s]", "width [µm]", "depth [µm]", "length [µm]", "error width", "error depth"});
  for (const auto& r : rows) {
    const auto cell = [&](const std::string& q) {
      return r["values"][q].is_number() ? fmt::format("{:.1f}", 1e6 * r["values"][q].get<double>()) : std::string("-");
    };
    const auto err = [&](const std::string& q) {
      const json e = campaign::relative_error(r["values"][q], (*ref)["values"][q]);
      return e.is_number() ? fmt::format("{:+.1f} %", 100.0 * e.get<double>()) : std::string("-");
    };
    std::string physics;
    for (const auto& p : r["physics"]) physics += (physics.empty() ? "" : " + ") + p.get<std::string>();
    t.row({fmt::format("{}", r["rung"].get<int>()), esc(physics), spacing_text(r["spacing_m"]), esc(r["status"].get<std::string>()),
           r["wall_s"].is_number() ? fmt::format("{:.2f}", r["wall_s"].get<double>()) : "-", cell("melt_pool.width_m"),
           cell("melt_pool.depth_m"), cell("melt_pool.length_m"), err("melt_pool.width_m"), err("melt_pool.depth_m")});
  }
  return out + t.html();
}

}  // namespace

std::string accuracy_section(campaign::Db& db, const campaign::ReportReader& reader) {
  std::string body;
  for (const auto& name : reader.accuracy_studies()) body += one_study(db, name);
  if (body.empty()) body = absent("No accuracy study in this database (lpbf study accuracy).");
  return section("accuracy", "Accuracy vs cost", body);
}

}  // namespace lpbf::report
