#include "campaign/report/html.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/core.h>

#include "campaign/report/svg_plot.hpp"

namespace lpbf::report {

std::string esc(const std::string& text) { return xml_escape(text); }

Table::Table(std::vector<std::string> head, std::string css_class) : head_(std::move(head)), class_(std::move(css_class)) {}

Table& Table::row(std::vector<std::string> cells) {
  cells.resize(std::max(cells.size(), head_.size()));
  rows_.push_back(std::move(cells));
  return *this;
}

std::string Table::html() const {
  std::string out = class_.empty() ? "<table>" : fmt::format("<table class=\"{}\">", class_);
  if (std::any_of(head_.begin(), head_.end(), [](const std::string& h) { return !h.empty(); })) {
    out += "<thead><tr>";
    for (const auto& h : head_) out += fmt::format("<th>{}</th>", h);
    out += "</tr></thead>";
  }
  out += "<tbody>";
  for (const auto& r : rows_) {
    out += "<tr>";
    for (const auto& c : r) out += fmt::format("<td>{}</td>", c);
    out += "</tr>";
  }
  return out + "</tbody></table>";
}

std::string section(const std::string& id, const std::string& title, const std::string& body) {
  return fmt::format("<section id=\"{}\"><h2>{}</h2>{}</section>\n", id, esc(title), body);
}

std::string absent(const std::string& text) { return fmt::format("<p class=\"absent\">{}</p>", esc(text)); }

std::string details(const std::string& summary_text, const std::string& body_html) {
  return fmt::format("<details><summary>{}</summary>{}</details>", esc(summary_text), body_html);
}

std::string pre(const std::string& text) { return fmt::format("<pre>{}</pre>", esc(text)); }

std::string number(const std::optional<double>& v, const char* spec, double scale) {
  if (!v || !std::isfinite(*v)) return "-";
  return fmt::format(fmt::runtime(spec), scale * *v);
}

DisplayUnit display_unit(const std::string& q) {
  const auto ends = [&](const std::string& s) { return q.size() > s.size() && q.compare(q.size() - s.size(), s.size(), s) == 0; };
  const auto strip = [&](std::size_t n) { return q.substr(0, q.size() - n); };
  if (ends("_m")) return {1e6, "µm", strip(2) + " [µm]"};
  if (ends("_m3")) return {1e18, "µm³", strip(3) + " [µm³]"};
  if (ends("_K")) return {1.0, "K", strip(2) + " [K]"};
  if (ends("_W")) return {1.0, "W", strip(2) + " [W]"};
  if (ends("_m_per_s")) return {1.0, "m/s", strip(8) + " [m/s]"};
  if (ends("_s")) return {1.0, "s", strip(2) + " [s]"};
  if (q.find("K_per_s") != std::string::npos) return {1.0, "K/s", q + " [K/s]"};
  if (q.find("alpha") != std::string::npos || q.find("beta") != std::string::npos || q == "absorptivity" ||
      ends(".absorptivity"))
    return {1.0, "", q + " [-]"};
  return {1.0, "", q};
}

std::string regime_colour(const std::string& regime) {
  if (regime == "conduction") return "#2c7bb6";
  if (regime == "keyhole") return "#d7191c";
  if (regime == "lack_of_fusion") return "#fdae61";
  if (regime == "no_melting") return "#bdbdbd";
  return "#7f7f7f";
}

}  // namespace lpbf::report
