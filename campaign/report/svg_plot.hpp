#pragma once
// Plots as inline SVG for the campaign report (one self-contained page, no scripts): linear or
// log axes with 1-2-5 ticks, scatter with error bars, lines, a parity line, a heat map with its
// colour bar and a legend. Everything is given in data units; points outside the axis ranges
// (or non-finite, or <= 0 on a log axis) are not drawn, so the caller's ranges are the truth.
#include <string>
#include <vector>

namespace lpbf::report {

struct Axis {
  std::string label;  // with its unit, e.g. "scan speed [m/s]"
  double lo = 0.0, hi = 1.0;
  bool log = false;
};

// A range covering the finite values (the positive ones on a log axis), padded by `pad` of
// the span on each side (a factor on log axes); a single value gets a span of 10 % of itself
// (or 1 around zero); no value gives [0, 1] ([1, 10] on a log axis).
Axis axis_for(std::string label, const std::vector<double>& values, bool log = false, double pad = 0.05);

// Where v lies along the axis, 0 at lo and 1 at hi (in log10 on a log axis), and back.
double axis_fraction(const Axis& axis, double v);
double axis_value(const Axis& axis, double fraction);

// Tick positions inside [lo, hi]: multiples of a 1-2-5 step giving about `target` ticks;
// on a log axis the decades (with 2 and 5 when fewer than three decades are in range, every
// multiple within one decade, and 1-2-5 steps when even those leave fewer than two ticks).
std::vector<double> ticks(const Axis& axis, int target = 6);
// A tick's text: no more digits than the step needs (0.4, 0.6, ... not 0.6000000000000001).
std::string tick_label(double value, const Axis& axis);

std::string xml_escape(const std::string& text);
// Sequential colour map (viridis, by its published anchor colours) at t in [0, 1], "#rrggbb".
std::string colour_at(double t);

enum class Marker { Circle, Square, Triangle, Diamond, Cross };

struct Style {
  std::string colour = "#1f77b4";
  Marker marker = Marker::Circle;
  double size_px = 4.0;
  double line_px = 1.5;
  bool dashed = false;
};

class Plot {
 public:
  // The frame keeps its size; a legend and a colour bar are added below it, growing the height.
  Plot(Axis x, Axis y, std::string title = "", int width_px = 600, int height_px = 400);

  // y_err: symmetric error bars, empty or one per point; tips: hover text per point (SVG <title>).
  void scatter(const std::vector<double>& x, const std::vector<double>& y, const Style& style, const std::string& name = "",
               const std::vector<double>& y_err = {}, const std::vector<std::string>& tips = {});
  void line(const std::vector<double>& x, const std::vector<double>& y, const Style& style, const std::string& name = "");
  // Segments (x0, y0, x1, y1) drawn as one path, e.g. a boundary between regions.
  void segments(const std::vector<double>& xyxy, const Style& style, const std::string& name = "");
  // y = x across the part of the frame where both axes overlap.
  void parity_line(const std::string& name = "y = x");
  // Cells centred on x_centres[i], y_centres[j] with value[i * ny + j], coloured over [vmin, vmax].
  void heatmap(const std::vector<double>& x_centres, const std::vector<double>& y_centres, const std::vector<double>& value,
               double vmin, double vmax, const std::string& colour_bar_label);
  // A note in the frame's top-left corner.
  void note(const std::string& text);

  const Axis& x_axis() const { return x_; }
  const Axis& y_axis() const { return y_; }
  // Pixel position of a data value (for tests and overlays); NaN when it cannot be drawn.
  double px_x(double x) const;
  double px_y(double y) const;

  std::string svg() const;

 private:
  struct Entry {
    std::string name;
    Style style;
    bool marker;
  };
  double frac(const Axis& a, double v) const;
  void add_legend(const std::string& name, const Style& style, bool marker);

  Axis x_, y_;
  std::string title_;
  int width_, height_;
  double left_ = 72, top_ = 30, bottom_ = 48, right_ = 20;
  std::string body_;
  std::vector<Entry> legend_;
  std::vector<std::string> notes_;
  std::string colour_bar_;  // the bar's label and range, set by heatmap()
  double bar_lo_ = 0, bar_hi_ = 1;
};

}  // namespace lpbf::report
