// The process-window section: the P-v map of each campaign (regime of every case, the boundary
// between regimes, measured points) and the maps of every power x speed surrogate.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/report/html.hpp"
#include "campaign/report/regime_boundary.hpp"
#include "campaign/report/sections.hpp"
#include "campaign/report/svg_plot.hpp"
#include "campaign/surrogate/surrogate.hpp"

namespace lpbf::report {

namespace {

constexpr const char* kPower = "laser.power_W";
constexpr const char* kSpeed = "laser.speed_m_per_s";
const std::string kSpeedLabel = "scan speed [m/s]", kPowerLabel = "laser power [W]";

Style regime_style(const std::string& regime) { return Style{regime_colour(regime), Marker::Circle, 6.0}; }

std::string case_tip(const campaign::ReportCase& c) {
  std::string t = fmt::format("{}: P = {} W, v = {} m/s, {}", c.case_id.substr(0, 12), number(c.power_W, "{:g}"),
                              number(c.speed_m_per_s, "{:g}"), c.status);
  if (!c.regime.empty()) t += fmt::format(", {}, depth {} µm, width {} µm", c.regime, number(c.depth_m, "{:.1f}", 1e6),
                                          number(c.width_m, "{:.1f}", 1e6));
  return t;
}

void overlay_measured(Plot& plot, const std::vector<MeasuredPoint>& measured) {
  if (measured.empty()) return;
  std::vector<double> v, p;
  std::vector<std::string> tips;
  for (const auto& m : measured) {
    v.push_back(m.speed_m_per_s);
    p.push_back(m.power_W);
    tips.push_back(m.label);
  }
  plot.scatter(v, p, Style{"#ffffff", Marker::Diamond, 5.0}, "measured (calibration data)", {}, tips);
}

std::string campaign_map(const campaign::ReportCampaign& k, const std::vector<campaign::ReportCase>& cases,
                         const std::vector<MeasuredPoint>& measured) {
  std::vector<double> all_v, all_p;
  std::set<std::pair<double, double>> distinct;
  for (const auto& c : cases)
    if (c.power_W && c.speed_m_per_s) {
      all_v.push_back(*c.speed_m_per_s);
      all_p.push_back(*c.power_W);
      distinct.insert({*c.power_W, *c.speed_m_per_s});
    }
  if (distinct.size() < 2)
    return absent(fmt::format("Campaign '{}': {} — no power x speed map.", k.name,
                              distinct.empty() ? std::string("no case with a power and a speed")
                                               : fmt::format("every case at P = {:g} W, v = {:g} m/s", distinct.begin()->first,
                                                             distinct.begin()->second)));
  for (const auto& m : measured) {
    all_v.push_back(m.speed_m_per_s);
    all_p.push_back(m.power_W);
  }
  // Powers over more than a decade (a sweep down to where melting stops) read better on a log axis.
  const auto [p_lo, p_hi] = std::minmax_element(all_p.begin(), all_p.end());
  const bool log_power = *p_lo > 0 && *p_hi / *p_lo >= 8.0;
  Plot plot(axis_for(kSpeedLabel, all_v, false, 0.08), axis_for(kPowerLabel, all_p, log_power, 0.08),
            fmt::format("process window: campaign {}", k.name), 640, 460);
  // Regimes in a fixed order, then the states of cases without a result.
  std::map<std::string, std::vector<const campaign::ReportCase*>> by_regime, unfinished;
  std::vector<BoundaryPoint> finished;
  for (const auto& c : cases) {
    if (!c.power_W || !c.speed_m_per_s) continue;
    if (c.status == "ok" && !c.regime.empty()) {
      by_regime[c.regime].push_back(&c);
      finished.push_back({*c.speed_m_per_s, *c.power_W, c.regime});
    } else {
      unfinished[c.status].push_back(&c);
    }
  }
  const auto segs = regime_boundary(finished, plot.x_axis(), plot.y_axis());
  if (!segs.empty()) plot.segments(segs, Style{"#222222", Marker::Circle, 0, 2.0, true}, "regime boundary (nearest case)");
  const auto draw = [&](const std::vector<const campaign::ReportCase*>& list, const Style& s, const std::string& name) {
    std::vector<double> v, p;
    std::vector<std::string> tips;
    for (const auto* c : list) {
      v.push_back(*c->speed_m_per_s);
      p.push_back(*c->power_W);
      tips.push_back(case_tip(*c));
    }
    plot.scatter(v, p, s, fmt::format("{} ({})", name, list.size()), {}, tips);
  };
  for (const auto& [regime, list] : by_regime) draw(list, regime_style(regime), regime);
  for (const auto& [status, list] : unfinished)
    draw(list, Style{status == "not run" || status == "running" ? "#9e9e9e" : "#000000", Marker::Cross, 5.0}, status);
  overlay_measured(plot, measured);
  std::string regimes;
  for (const auto& [regime, list] : by_regime) regimes += fmt::format("{}{} {}", regimes.empty() ? "" : ", ", list.size(), regime);
  std::string text = fmt::format("<h3>Campaign {}</h3><p>{} case(s) with a result: {}.{}</p>", esc(k.name), finished.size(),
                                 esc(regimes.empty() ? "none" : regimes),
                                 by_regime.size() > 1 ? " The dashed line separates cases of different regime (each point of the "
                                                        "map takes the regime of the nearest case, in fractions of each axis)."
                                                      : " One regime only: no boundary inside this map.");
  text += fmt::format("<figure>{}</figure>", plot.svg());
  Table t({"case", "power [W]", "speed [m/s]", "status", "regime", "depth [µm]", "width [µm]", "max T [K]"});
  for (const auto& c : cases)
    t.row({fmt::format("<code>{}</code>", esc(c.case_id.substr(0, 12))), number(c.power_W, "{:g}"), number(c.speed_m_per_s, "{:g}"),
           esc(c.status), esc(c.regime), number(c.depth_m, "{:.1f}", 1e6), number(c.width_m, "{:.1f}", 1e6),
           number(c.max_T_K, "{:.0f}")});
  return text + details(fmt::format("every case of '{}' ({})", k.name, cases.size()), t.html());
}

// Mean and sd of a power x speed surrogate on a grid over its training box.
std::string surrogate_maps(const campaign::ReportSurrogate& s, const std::vector<MeasuredPoint>& measured) {
  const auto model = surrogate::Surrogate::from_json(nlohmann::json::parse(s.model_json));
  const auto& in = model.inputs();
  const auto ip = std::find(in.begin(), in.end(), kPower) - in.begin(), iv = std::find(in.begin(), in.end(), kSpeed) - in.begin();
  const auto n_in = static_cast<std::ptrdiff_t>(in.size());
  if (ip == n_in || iv == n_in) return "";
  const auto& box = model.box();
  constexpr int kN = 40;
  std::vector<double> vc(kN), pc(kN);
  for (int i = 0; i < kN; ++i) {
    vc[i] = box.lower[iv] + (box.upper[iv] - box.lower[iv]) * i / (kN - 1);
    pc[i] = box.lower[ip] + (box.upper[ip] - box.lower[ip]) * i / (kN - 1);
  }
  Eigen::MatrixXd X(kN * kN, n_in);
  std::string fixed;
  for (Eigen::Index c = 0; c < n_in; ++c) {
    if (c == ip || c == iv) continue;
    const double mid = 0.5 * (box.lower[c] + box.upper[c]);
    X.col(c).setConstant(mid);
    fixed += fmt::format("{}{} = {:g}", fixed.empty() ? "" : ", ", in[static_cast<std::size_t>(c)], mid);
  }
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) {
      X(i * kN + j, iv) = vc[i];
      X(i * kN + j, ip) = pc[j];
    }
  const auto pred = model.predict(X);
  const DisplayUnit u = display_unit(model.response());
  std::vector<double> mean(kN * kN), sd(kN * kN);
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    mean[static_cast<std::size_t>(r)] = u.scale * pred.mean[r];
    sd[static_cast<std::size_t>(r)] = u.scale * std::sqrt(std::max(0.0, pred.variance[r]));
  }
  std::vector<double> tv, tp;
  for (Eigen::Index r = 0; r < model.training_x().rows(); ++r) {
    tv.push_back(model.training_x()(r, iv));
    tp.push_back(model.training_x()(r, ip));
  }
  const Axis ax{kSpeedLabel, box.lower[iv], box.upper[iv]}, ay{kPowerLabel, box.lower[ip], box.upper[ip]};
  std::string out = fmt::format("<h3>Surrogate model {} ({}, {}) of campaign {}</h3><p>Trained on {} case(s); ", s.model_id, esc(s.kind),
                                esc(model.response()), esc(s.campaign.empty() ? "-" : s.campaign), s.training_points);
  out += fixed.empty() ? "inputs power and speed only." : esc(fmt::format("other inputs at their mid-range: {}.", fixed));
  out += "</p><div class=\"row\">";
  const auto panel = [&](const std::vector<double>& v, const std::string& what) {
    Plot plot(ax, ay, fmt::format("model {}: {} of {}", s.model_id, what, model.response()), 460, 360);
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    plot.heatmap(vc, pc, v, *lo, *hi, fmt::format("{} {}", what, u.unit.empty() ? "" : "[" + u.unit + "]"));
    plot.scatter(tv, tp, Style{"#ffffff", Marker::Circle, 3.5}, "training cases");
    overlay_measured(plot, measured);
    return fmt::format("<figure>{}</figure>", plot.svg());
  };
  out += panel(mean, "mean") + panel(sd, "± sd");
  return out + "</div>";
}

}  // namespace

std::string window_section(const campaign::ReportReader& reader) {
  const auto measured = measured_points(reader.calibrations());
  std::string body;
  for (const auto& k : reader.campaigns()) body += campaign_map(k, reader.cases(k), measured);
  if (reader.campaigns().empty()) body += absent("No campaign in this database.");
  std::string maps;
  for (const auto& s : reader.surrogates()) maps += surrogate_maps(s, measured);
  body += maps.empty() ? absent("No surrogate over laser.power_W and laser.speed_m_per_s is fitted in this database "
                                "(lpbf surrogate fit --inputs laser.power_W,laser.speed_m_per_s ...).")
                       : maps;
  if (measured.empty()) body += absent("No calibration dataset in this database: no measured points to overlay.");
  return section("process-window", "Process window", body);
}

}  // namespace lpbf::report
