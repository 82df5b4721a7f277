#include "campaign/report/svg_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <fmt/core.h>

namespace lpbf::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double step_of(const Axis& a, int target) {
  const double span = a.hi - a.lo;
  if (!(span > 0) || !std::isfinite(span)) return 1.0;
  // The 1-2-5 step whose number of intervals is closest to the target.
  const double mag = std::pow(10.0, std::floor(std::log10(span / std::max(1, target))));
  double best = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (std::abs(span / (m * mag) - target) < std::abs(span / best - target)) best = m * mag;
  return best;
}

std::string num(double v) { return fmt::format("{:.1f}", v); }

// A legend swatch or a data point: the marker's shape centred on (cx, cy).
std::string marker_svg(const Style& s, double cx, double cy, const std::string& cls, const std::string& tip) {
  const double r = s.size_px;
  const std::string title = tip.empty() ? "" : fmt::format("<title>{}</title>", xml_escape(tip));
  const std::string fill = fmt::format("fill=\"{}\" stroke=\"#222\" stroke-width=\"0.6\"", s.colour);
  switch (s.marker) {
    case Marker::Square:
      return fmt::format("<rect class=\"{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {}>{}</rect>", cls, num(cx - r),
                         num(cy - r), num(2 * r), num(2 * r), fill, title);
    case Marker::Triangle:
      return fmt::format("<path class=\"{}\" d=\"M{},{} L{},{} L{},{} Z\" {}>{}</path>", cls, num(cx), num(cy - 1.2 * r),
                         num(cx + 1.1 * r), num(cy + 0.8 * r), num(cx - 1.1 * r), num(cy + 0.8 * r), fill, title);
    case Marker::Diamond:
      return fmt::format("<path class=\"{}\" d=\"M{},{} L{},{} L{},{} L{},{} Z\" {}>{}</path>", cls, num(cx), num(cy - 1.3 * r),
                         num(cx + r), num(cy), num(cx), num(cy + 1.3 * r), num(cx - r), num(cy), fill, title);
    case Marker::Cross:
      return fmt::format("<path class=\"{}\" d=\"M{},{} L{},{} M{},{} L{},{}\" stroke=\"{}\" stroke-width=\"2\" fill=\"none\">{}</path>",
                         cls, num(cx - r), num(cy - r), num(cx + r), num(cy + r), num(cx - r), num(cy + r), num(cx + r),
                         num(cy - r), s.colour, title);
    case Marker::Circle:
      break;
  }
  return fmt::format("<circle class=\"{}\" cx=\"{}\" cy=\"{}\" r=\"{}\" {}>{}</circle>", cls, num(cx), num(cy), num(r), fill, title);
}

std::string stroke_of(const Style& s) {
  return fmt::format("fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{}", s.colour, s.line_px,
                     s.dashed ? " stroke-dasharray=\"6 4\"" : "");
}

}  // namespace

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string colour_at(double t) {
  static const std::array<std::array<int, 3>, 9> anchors = {{{68, 1, 84},
                                                             {71, 44, 122},
                                                             {59, 81, 139},
                                                             {44, 113, 142},
                                                             {33, 144, 141},
                                                             {39, 173, 129},
                                                             {92, 200, 99},
                                                             {170, 220, 50},
                                                             {253, 231, 37}}};
  if (!std::isfinite(t)) return "#cccccc";
  t = std::clamp(t, 0.0, 1.0) * static_cast<double>(anchors.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(t), anchors.size() - 2);
  const double f = t - static_cast<double>(i);
  std::array<int, 3> c{};
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<int>(std::lround(anchors[i][k] + f * (anchors[i + 1][k] - anchors[i][k])));
  return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
}

Axis axis_for(std::string label, const std::vector<double>& values, bool log, double pad) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    if (!std::isfinite(v) || (log && v <= 0)) continue;
    const double w = log ? std::log10(v) : v;
    lo = std::min(lo, w);
    hi = std::max(hi, w);
  }
  if (!(hi >= lo)) return log ? Axis{std::move(label), 1.0, 10.0, true} : Axis{std::move(label), 0.0, 1.0, false};
  if (hi == lo) {
    const double d = log ? 0.1 : (lo == 0 ? 1.0 : 0.1 * std::abs(lo));
    lo -= d;
    hi += d;
  } else {
    const double d = pad * (hi - lo);
    lo -= d;
    hi += d;
  }
  if (log) return {std::move(label), std::pow(10.0, lo), std::pow(10.0, hi), true};
  return {std::move(label), lo, hi, false};
}

double axis_fraction(const Axis& a, double v) {
  return a.log ? (std::log10(v) - std::log10(a.lo)) / (std::log10(a.hi) - std::log10(a.lo)) : (v - a.lo) / (a.hi - a.lo);
}

double axis_value(const Axis& a, double f) {
  return a.log ? std::pow(10.0, std::log10(a.lo) + f * (std::log10(a.hi) - std::log10(a.lo))) : a.lo + f * (a.hi - a.lo);
}

std::vector<double> ticks(const Axis& a, int target) {
  std::vector<double> t;
  if (!(a.hi > a.lo)) return t;
  if (a.log) {
    const int k0 = static_cast<int>(std::ceil(std::log10(a.lo) - 1e-9)), k1 = static_cast<int>(std::floor(std::log10(a.hi) + 1e-9));
    const std::vector<double> mantissas = k1 - k0 >= 2 ? std::vector<double>{1} : k1 - k0 >= 0 ? std::vector<double>{1, 2, 5}
                                                                                                : std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9};
    for (int k = k0 - 1; k <= k1; ++k)
      for (double m : mantissas) {
        const double v = m * std::pow(10.0, k);
        if (v >= a.lo * (1 - 1e-9) && v <= a.hi * (1 + 1e-9)) t.push_back(v);
      }
    // A range between two of those (0.13 .. 0.19 s): evenly spaced ticks still name it.
    if (t.size() < 2) return ticks(Axis{a.label, a.lo, a.hi, false}, target);
    return t;
  }
  const double step = step_of(a, target);
  const auto k0 = static_cast<long long>(std::ceil(a.lo / step - 1e-9)), k1 = static_cast<long long>(std::floor(a.hi / step + 1e-9));
  for (long long k = k0; k <= k1; ++k) t.push_back(static_cast<double>(k) * step);
  return t;
}

std::string tick_label(double v, const Axis& a) {
  if (a.log) return fmt::format("{:g}", v);
  const double step = step_of(a, 6);
  if (std::abs(v) < 1e-9 * step) v = 0.0;
  const double biggest = std::max(std::abs(a.lo), std::abs(a.hi));
  if (biggest >= 1e6 || step < 1e-4) return fmt::format("{:.3g}", v);
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  return fmt::format("{:.{}f}", v, decimals);
}

Plot::Plot(Axis x, Axis y, std::string title, int width_px, int height_px)
    : x_(std::move(x)), y_(std::move(y)), title_(std::move(title)), width_(width_px), height_(height_px) {}

double Plot::frac(const Axis& a, double v) const {
  if (!std::isfinite(v) || (a.log && v <= 0)) return kNaN;
  const double f = axis_fraction(a, v);
  return f >= -1e-9 && f <= 1 + 1e-9 ? f : kNaN;
}

double Plot::px_x(double x) const { return left_ + frac(x_, x) * (width_ - left_ - right_); }
double Plot::px_y(double y) const { return (height_ - bottom_) - frac(y_, y) * (height_ - bottom_ - top_); }

void Plot::add_legend(const std::string& name, const Style& style, bool marker) {
  if (!name.empty()) legend_.push_back({name, style, marker});
}

void Plot::scatter(const std::vector<double>& x, const std::vector<double>& y, const Style& s, const std::string& name,
                   const std::vector<double>& y_err, const std::vector<std::string>& tips) {
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    const double cx = px_x(x[i]), cy = px_y(y[i]);
    if (!std::isfinite(cx) || !std::isfinite(cy)) continue;
    if (i < y_err.size() && std::isfinite(y_err[i]) && y_err[i] > 0) {
      // Bars end at the frame: a bar beyond the range is drawn to its edge.
      const double top = std::min(y[i] + y_err[i], y_.hi), low = std::max(y[i] - y_err[i], y_.lo);
      const double py0 = px_y(top), py1 = px_y(y_.log && low <= 0 ? y_.lo : low);
      body_ += fmt::format("<path class=\"error-bar\" d=\"M{},{} V{} M{},{} H{} M{},{} H{}\" stroke=\"{}\" stroke-width=\"1\" fill=\"none\"/>",
                           num(cx), num(py0), num(py1), num(cx - 3), num(py0), num(cx + 3), num(cx - 3), num(py1), num(cx + 3),
                           s.colour);
    }
    body_ += marker_svg(s, cx, cy, "point", i < tips.size() ? tips[i] : std::string());
  }
  add_legend(name, s, true);
}

void Plot::line(const std::vector<double>& x, const std::vector<double>& y, const Style& s, const std::string& name) {
  std::string d;
  bool pen_down = false;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    const double cx = px_x(x[i]), cy = px_y(y[i]);
    if (!std::isfinite(cx) || !std::isfinite(cy)) {
      pen_down = false;
      continue;
    }
    d += fmt::format("{}{},{} ", pen_down ? "L" : "M", num(cx), num(cy));
    pen_down = true;
  }
  if (!d.empty()) body_ += fmt::format("<path class=\"line\" d=\"{}\" {}/>", d, stroke_of(s));
  add_legend(name, s, false);
}

void Plot::segments(const std::vector<double>& q, const Style& s, const std::string& name) {
  std::string d;
  for (std::size_t i = 0; i + 3 < q.size(); i += 4) {
    const double a = px_x(q[i]), b = px_y(q[i + 1]), c = px_x(q[i + 2]), e = px_y(q[i + 3]);
    if (std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(e))
      d += fmt::format("M{},{} L{},{} ", num(a), num(b), num(c), num(e));
  }
  if (!d.empty()) body_ += fmt::format("<path class=\"segments\" d=\"{}\" {}/>", d, stroke_of(s));
  add_legend(name, s, false);
}

void Plot::parity_line(const std::string& name) {
  const double lo = std::max(x_.lo, y_.lo), hi = std::min(x_.hi, y_.hi);
  if (!(hi > lo)) return;
  std::vector<double> v = {lo, hi};
  if (x_.log || y_.log)
    for (int k = 1; k < 32; ++k) v.insert(v.end() - 1, lo * std::pow(hi / lo, k / 32.0));
  line(v, v, Style{"#555555", Marker::Circle, 0, 1.0, true}, name);
}

void Plot::heatmap(const std::vector<double>& xc, const std::vector<double>& yc, const std::vector<double>& value, double vmin,
                   double vmax, const std::string& bar_label) {
  // Cell edges halfway (in pixels) between neighbouring centres; the outer ones a half-cell out.
  const auto edges = [](std::vector<double> p, double lo, double hi) {
    std::vector<double> e(p.size() + 1);
    for (std::size_t i = 1; i < p.size(); ++i) e[i] = 0.5 * (p[i - 1] + p[i]);
    e.front() = p.size() > 1 ? p[0] - (e[1] - p[0]) : lo;
    e.back() = p.size() > 1 ? p.back() + (p.back() - e[p.size() - 1]) : hi;
    for (auto& v : e) v = std::clamp(v, std::min(lo, hi), std::max(lo, hi));
    return e;
  };
  std::vector<double> px, py;
  for (double v : xc) px.push_back(px_x(v));
  for (double v : yc) py.push_back(px_y(v));
  if (std::any_of(px.begin(), px.end(), [](double v) { return !std::isfinite(v); }) ||
      std::any_of(py.begin(), py.end(), [](double v) { return !std::isfinite(v); }) || value.size() != xc.size() * yc.size())
    return;
  const auto ex = edges(px, left_, width_ - right_), ey = edges(py, height_ - bottom_, top_);
  std::string cells;
  for (std::size_t i = 0; i < xc.size(); ++i)
    for (std::size_t j = 0; j < yc.size(); ++j) {
      const double x0 = std::min(ex[i], ex[i + 1]), y0 = std::min(ey[j], ey[j + 1]);
      const double t = vmax > vmin ? (value[i * yc.size() + j] - vmin) / (vmax - vmin) : 0.5;
      cells += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>", num(x0), num(y0),
                           num(std::abs(ex[i + 1] - ex[i]) + 0.5), num(std::abs(ey[j + 1] - ey[j]) + 0.5), colour_at(t));
    }
  body_ += fmt::format("<g class=\"heatmap\" shape-rendering=\"crispEdges\">{}</g>", cells);
  colour_bar_ = bar_label;
  bar_lo_ = vmin;
  bar_hi_ = vmax;
}

void Plot::note(const std::string& text) { notes_.push_back(text); }

std::string Plot::svg() const {
  const double fx0 = left_, fx1 = width_ - right_, fy0 = top_, fy1 = height_ - bottom_;
  // Legend rows below the x label, entries flowing left to right.
  std::string legend;
  double lx = fx0, ly = height_ + 4;
  for (const auto& e : legend_) {
    const double w = 34 + 6.6 * static_cast<double>(e.name.size());
    if (lx + w > width_ && lx > fx0) {
      lx = fx0;
      ly += 18;
    }
    legend += e.marker ? marker_svg(e.style, lx + 8, ly, "legend-mark", "")
                       : fmt::format("<path d=\"M{},{} H{}\" {}/>", num(lx), num(ly), num(lx + 18), stroke_of(e.style));
    legend += fmt::format("<text x=\"{}\" y=\"{}\">{}</text>", num(lx + 24), num(ly + 4), xml_escape(e.name));
    lx += w;
  }
  double total_h = legend_.empty() ? height_ : ly + 14;
  std::string bar;
  if (!colour_bar_.empty()) {
    const double by = total_h + 4, bw = (fx1 - fx0) * 0.6, bx = fx0;
    for (int k = 0; k < 40; ++k)
      bar += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"10\" fill=\"{}\"/>", num(bx + bw * k / 40.0), num(by),
                         num(bw / 40.0 + 0.5), colour_at((k + 0.5) / 40.0));
    const Axis ba{"", bar_lo_, bar_hi_, false};
    bar += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", num(bx), num(by + 24), tick_label(bar_lo_, ba));
    bar += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", num(bx + bw), num(by + 24), tick_label(bar_hi_, ba));
    bar += fmt::format("<text x=\"{}\" y=\"{}\">{}</text>", num(bx + bw + 30), num(by + 10), xml_escape(colour_bar_));
    bar = fmt::format("<g class=\"colour-bar\" shape-rendering=\"crispEdges\">{}</g>", bar);
    total_h = by + 32;
  }
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"sans-serif\" font-size=\"12\"><title>{}</title>"
      "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>",
      width_, num(total_h), width_, num(total_h), xml_escape(title_.empty() ? y_.label + " vs " + x_.label : title_));
  if (!title_.empty())
    out += fmt::format("<text class=\"plot-title\" x=\"{}\" y=\"18\" text-anchor=\"middle\" font-weight=\"bold\">{}</text>",
                       num(0.5 * (fx0 + fx1)), xml_escape(title_));
  std::string grid, labels;
  for (double t : ticks(x_)) {
    const double p = px_x(t);
    grid += fmt::format("M{},{} V{} ", num(p), num(fy0), num(fy1));
    labels += fmt::format("<text class=\"tick x\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", num(p), num(fy1 + 15),
                          tick_label(t, x_));
  }
  for (double t : ticks(y_)) {
    const double p = px_y(t);
    grid += fmt::format("M{},{} H{} ", num(fx0), num(p), num(fx1));
    labels += fmt::format("<text class=\"tick y\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>", num(fx0 - 5), num(p + 4),
                          tick_label(t, y_));
  }
  out += fmt::format("<path class=\"grid\" d=\"{}\" stroke=\"#e3e3e3\" stroke-width=\"1\" fill=\"none\"/>", grid);
  out += body_;
  out += fmt::format("<rect class=\"frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>", num(fx0),
                     num(fy0), num(fx1 - fx0), num(fy1 - fy0));
  out += labels;
  out += fmt::format("<text class=\"axis-label x\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", num(0.5 * (fx0 + fx1)),
                     num(fy1 + 34), xml_escape(x_.label));
  out += fmt::format("<text class=\"axis-label y\" transform=\"translate({},{}) rotate(-90)\" text-anchor=\"middle\">{}</text>", 16,
                     num(0.5 * (fy0 + fy1)), xml_escape(y_.label));
  for (std::size_t i = 0; i < notes_.size(); ++i)
    out += fmt::format("<text class=\"note\" x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#333\">{}</text>", num(fx0 + 6),
                       num(fy0 + 14 + 13 * static_cast<double>(i)), xml_escape(notes_[i]));
  if (!legend_.empty()) out += fmt::format("<g class=\"legend\">{}</g>", legend);
  return out + bar + "</svg>";
}

}  // namespace lpbf::report
