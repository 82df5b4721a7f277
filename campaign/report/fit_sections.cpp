// The sections on fitted models: surrogate cross-validation parity and calibration parity,
// residuals and parameters, and the measured points the window section overlays.
#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/calibrate/calibration_file.hpp"
#include "campaign/report/html.hpp"
#include "campaign/report/sections.hpp"
#include "campaign/report/svg_plot.hpp"
#include "campaign/surrogate/surrogate.hpp"
#include "solver/base/error.hpp"

namespace lpbf::report {

using nlohmann::json;

namespace {

double num_or_nan(const json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

// A parity plot of one quantity: x against y with y error bars, both on the same range.
std::string parity_plot(const std::string& title, const std::string& x_label, const std::string& y_label,
                        const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& y_err,
                        const std::vector<std::string>& tips, const std::string& series) {
  std::vector<double> all = x;
  for (std::size_t i = 0; i < y.size(); ++i) {
    all.push_back(y[i]);
    if (i < y_err.size() && std::isfinite(y_err[i])) {
      all.push_back(y[i] + y_err[i]);
      all.push_back(y[i] - y_err[i]);
    }
  }
  const Axis range = axis_for("", all, false, 0.06);
  Plot plot(Axis{x_label, range.lo, range.hi}, Axis{y_label, range.lo, range.hi}, title, 440, 400);
  plot.parity_line();
  plot.scatter(x, y, Style{"#2c7bb6", Marker::Circle, 4.5}, series, y_err, tips);
  return fmt::format("<figure>{}</figure>", plot.svg());
}

std::string surrogate_parity(const campaign::ReportSurrogate& s) {
  const json model = json::parse(s.model_json);
  const json cv = model.value("cross_validation", json());
  const std::string head = fmt::format("model {} ({}, {} of campaign {}, {} points)", s.model_id, s.kind, s.response,
                                       s.campaign.empty() ? "-" : s.campaign, s.training_points);
  if (!cv.is_object()) return absent(fmt::format("Surrogate {}: not cross-validated (fewer than 3 training points).", head));
  if (!cv.contains("predicted"))
    return absent(fmt::format("Surrogate {}: only the cross-validation scalars are stored (RMSE {}); refit it with `lpbf surrogate fit` "
                              "to store the held-out predictions this plot needs.",
                              head, number(s.cv_rmse)));
  const auto m = surrogate::Surrogate::from_json(model);
  const DisplayUnit u = display_unit(s.response);
  std::vector<double> x, y, e;
  std::vector<std::string> tips;
  for (Eigen::Index i = 0; i < m.training_y().size() && i < static_cast<Eigen::Index>(cv["predicted"].size()); ++i) {
    x.push_back(u.scale * m.training_y()[i]);
    y.push_back(u.scale * num_or_nan(cv["predicted"][static_cast<std::size_t>(i)]));
    e.push_back(cv.contains("predicted_sd") ? u.scale * num_or_nan(cv["predicted_sd"][static_cast<std::size_t>(i)]) : std::nan(""));
    std::string at;
    for (Eigen::Index c = 0; c < m.training_x().cols(); ++c)
      at += fmt::format("{}{} = {:g}", c ? ", " : "", m.inputs()[static_cast<std::size_t>(c)], m.training_x()(i, c));
    tips.push_back(fmt::format("{}: simulated {:.4g}, held-out {:.4g} ± {:.2g}", at, x.back(), y.back(), e.back()));
  }
  std::string out = fmt::format("<h3>Surrogate {}</h3><p>{}-fold cross-validation: RMSE {} {}, relative RMSE {} (1 = no better than "
                                "the mean), mean squared z {} (≈ 1 when the sd is honest).</p>",
                                esc(head), cv.value("folds", 0), number(s.cv_rmse, "{:.3g}", u.scale), esc(u.unit),
                                number(s.cv_relative_rmse, "{:.3f}"), number(num_or_nan(cv.value("mean_squared_z", json())), "{:.2f}"));
  return out + parity_plot(fmt::format("model {}: held-out vs simulated", s.model_id), "simulated " + u.label,
                           "held-out prediction " + u.label, x, y, e, tips, "held-out mean ± sd");
}

std::string parameters_table(const json& r) {
  const json& unc = r.at("uncertainty");
  Table t({"parameter", "value", "sd", "sd (fit-scaled)", "95 % interval", "bounds", "at bound"});
  for (const auto& [key, value] : r.at("parameters").items()) {
    const json e = unc.at("parameters").value(key, json::object());
    const auto b = e.value("bounds", json::array());
    t.row({fmt::format("<code>{}</code>", esc(key)), fmt::format("{:.5g}", value.get<double>()),
           e.contains("sd") ? fmt::format("{:.3g}", e["sd"].get<double>()) : "-",
           e.contains("sd_scaled") ? fmt::format("{:.3g}", e["sd_scaled"].get<double>()) : "-",
           e.contains("ci95") ? fmt::format("[{:.5g}, {:.5g}]", e["ci95"][0].get<double>(), e["ci95"][1].get<double>()) : "-",
           b.size() == 2 ? fmt::format("[{:g}, {:g}]", b[0].get<double>(), b[1].get<double>()) : "-",
           e.contains("at_bound") && e["at_bound"].is_string() ? esc(e["at_bound"].get<std::string>()) : ""});
  }
  std::string out = t.html();
  if (!unc.value("note", std::string()).empty()) out += fmt::format("<p>{}</p>", esc(unc["note"].get<std::string>()));
  if (r.contains("warnings"))
    for (const auto& w : r["warnings"]) out += fmt::format("<p class=\"warning\">{}</p>", esc(w.get<std::string>()));
  return out;
}

// Parity (simulated vs measured ± sd) and residual z per data row, one pair per measured column.
std::string calibration_plots(const campaign::ReportCalibration& c, const json& r) {
  std::map<std::string, std::vector<const json*>> by_column;
  for (const auto& e : r.at("residuals")) by_column[e.at("column").get<std::string>()].push_back(&e);
  std::string out = "<div class=\"row\">";
  Table rows({"CSV line", "inputs", "column", "measured", "simulated", "sd", "z = (sim − meas)/sd"});
  for (const auto& [column, list] : by_column) {
    std::vector<double> meas, sim, sd, line, z;
    std::vector<std::string> tips;
    for (const json* e : list) {
      std::string in;
      for (const auto& [k, v] : e->at("inputs").items()) in += fmt::format("{}{} = {:g}", in.empty() ? "" : ", ", k, num_or_nan(v));
      meas.push_back(num_or_nan(e->at("measured")));
      sim.push_back(num_or_nan(e->at("simulated")));
      sd.push_back(num_or_nan(e->at("sd")));
      line.push_back(num_or_nan(e->at("line")));
      z.push_back(num_or_nan(e->value("residual_sd", json())));
      tips.push_back(fmt::format("line {:g} ({}): measured {:.4g} ± {:.2g}, simulated {:.4g}", line.back(), in, meas.back(), sd.back(),
                                 sim.back()));
      rows.row({fmt::format("{:g}", line.back()), esc(in), esc(column), fmt::format("{:.4g}", meas.back()),
                std::isfinite(sim.back()) ? fmt::format("{:.4g}", sim.back()) : "failed", fmt::format("{:.3g}", sd.back()),
                std::isfinite(z.back()) ? fmt::format("{:+.2f}", z.back()) : "-"});
    }
    out += parity_plot(fmt::format("calibration {}: {}", c.id, column), "simulated " + column + " (data unit)",
                       "measured " + column + " (data unit)", sim, meas, sd, tips, "measured ± sd");
    Plot res(axis_for("CSV line of the data row [-]", line, false, 0.1), [&] {
      std::vector<double> zz = z;
      zz.insert(zz.end(), {-2.0, 2.0});
      return axis_for("residual z = (sim − meas)/sd [-]", zz, false, 0.1);
    }(), fmt::format("calibration {}: residuals of {}", c.id, column), 440, 400);
    res.line({res.x_axis().lo, res.x_axis().hi}, {0.0, 0.0}, Style{"#555555", Marker::Circle, 0, 1.0, false});
    res.line({res.x_axis().lo, res.x_axis().hi}, {1.0, 1.0}, Style{"#999999", Marker::Circle, 0, 1.0, true}, "±1 sd");
    res.line({res.x_axis().lo, res.x_axis().hi}, {-1.0, -1.0}, Style{"#999999", Marker::Circle, 0, 1.0, true});
    res.scatter(line, z, Style{"#d7191c", Marker::Square, 4.0}, "residual per row", {}, tips);
    out += fmt::format("<figure>{}</figure>", res.svg());
  }
  return out + "</div>" + details(fmt::format("residuals per data row ({})", r.at("residuals").size()), rows.html());
}

std::string one_calibration(const campaign::ReportCalibration& c) {
  std::string out = fmt::format("<h3>Calibration {} '{}'</h3><p>{} mode, {}; status <b>{}</b>{}; campaign {}; data {}; started {}{}.</p>",
                                c.id, esc(c.name), esc(c.mode), esc(c.algorithm), esc(c.status),
                                c.reason.empty() ? "" : " (" + esc(c.reason) + ")", esc(c.campaign.empty() ? "-" : c.campaign),
                                fmt::format("<code>{}</code>", esc(c.data_path)), esc(c.started_utc),
                                c.finished_utc.empty() ? "" : ", finished " + esc(c.finished_utc));
  if (c.result_json.empty()) return out + absent("This calibration has no result (it did not finish): no parameters or residuals.");
  const json r = json::parse(c.result_json);
  out += fmt::format("<p>χ² = {} over {} observation(s), stop: {}; {} parameter vector(s) on the solver.</p>", number(c.chi2, "{:.4g}"),
                     r.value("observations", 0), esc(r.value("stop", std::string("-"))),
                     c.solver_evaluations ? fmt::format("{}", *c.solver_evaluations) : std::string("-"));
  out += parameters_table(r);
  out += calibration_plots(c, r);
  return out + details("calibration file", pre(c.calibration_toml));
}

}  // namespace

std::string cross_validation_section(const campaign::ReportReader& reader) {
  std::string body;
  for (const auto& s : reader.surrogates()) body += surrogate_parity(s);
  if (body.empty()) body = absent("No surrogate is fitted in this database (lpbf surrogate fit).");
  return section("cross-validation", "Surrogate cross-validation", body);
}

std::string calibration_section(const campaign::ReportReader& reader) {
  std::string body;
  for (const auto& c : reader.calibrations()) body += one_calibration(c);
  if (body.empty()) body = absent("No calibration in this database (lpbf calibrate).");
  return section("calibration", "Calibration", body);
}

std::vector<MeasuredPoint> measured_points(const std::vector<campaign::ReportCalibration>& calibrations) {
  std::vector<MeasuredPoint> out;
  for (const auto& c : calibrations) {
    if (c.result_json.empty()) continue;
    calibrate::CalibrationSpec spec;
    try {
      spec = calibrate::parse_calibration(c.calibration_toml, c.calibration_path);
    } catch (const Error&) {
      continue;  // written by another lpbf version: its rows are still in the calibration section
    }
    std::string power_col, speed_col;
    double power_scale = 1, speed_scale = 1;
    for (const auto& in : spec.inputs) {
      if (in.key == "laser.power_W") power_col = in.column, power_scale = in.scale;
      if (in.key == "laser.speed_m_per_s") speed_col = in.column, speed_scale = in.scale;
    }
    if (power_col.empty() || speed_col.empty()) continue;
    const json r = json::parse(c.result_json);
    std::map<int, MeasuredPoint> by_line;  // one point per data row, whatever its targets
    for (const auto& e : r.value("residuals", json::array())) {
      const json& in = e.at("inputs");
      if (!in.contains(power_col) || !in.contains(speed_col)) continue;
      auto& p = by_line[e.at("line").get<int>()];
      p.power_W = power_scale * num_or_nan(in[power_col]);
      p.speed_m_per_s = speed_scale * num_or_nan(in[speed_col]);
      p.label += fmt::format("{}{}: {} line {}, {} measured {:.4g}", p.label.empty() ? "" : "; ", c.name, c.data_path,
                             e.at("line").get<int>(), e.at("column").get<std::string>(), num_or_nan(e.at("measured")));
    }
    for (auto& [line, p] : by_line) out.push_back(std::move(p));
  }
  return out;
}

}  // namespace lpbf::report
