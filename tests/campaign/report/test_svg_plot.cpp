// campaign/report/svg_plot and regime_boundary: every plot is well-formed XML (xmllint), ticks
// are 1-2-5 multiples inside the range with labels of the step's precision, data map to the
// frame's edges, points off the axes are not drawn, and the regime boundary of a grid lies on
// the midlines between cases of different regime.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "campaign/report/regime_boundary.hpp"
#include "campaign/report/svg_plot.hpp"
#include "report_fixture.hpp"

namespace {

using namespace lpbf::report;
using namespace lpbf::report::test;

// xmllint's verdict on the text: "" when well-formed, else its complaint.
std::string xml_problems(const std::string& text) {
  const auto dir = scratch("svg-xml");
  write(dir / "plot.svg", text);
  const auto r = run_program({"xmllint", "--noout", "plot.svg"}, dir);
  return r.code == 0 ? std::string() : r.err + " (exit " + std::to_string(r.code) + ")";
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(SvgPlot, EveryElementKindIsWellFormedXml) {
  Plot p(Axis{"scan speed [m/s] <&> \"quoted\"", 0.4, 1.6}, Axis{"power [W]", 0, 250}, "a & b < c", 500, 300);
  p.scatter({0.5, 1.0, 1.5}, {100, 150, 200}, Style{}, "points <1>", {10, 20, 30}, {"tip & <tip>", "b", "c"});
  for (Marker m : {Marker::Square, Marker::Triangle, Marker::Diamond, Marker::Cross}) p.scatter({0.8}, {50}, Style{"#ff0000", m}, "m");
  p.line({0.4, 1.6}, {0, 250}, Style{"#00ff00", Marker::Circle, 0, 1, true}, "line");
  p.segments({0.5, 10, 0.5, 200}, Style{}, "segments");
  p.parity_line();
  p.heatmap({0.5, 1.0, 1.5}, {50, 150}, {1, 2, 3, 4, 5, 6}, 1, 6, "value [K]");
  p.note("note & <more>");
  const std::string svg = p.svg();
  EXPECT_EQ(xml_problems(svg), "");
  EXPECT_NE(svg.find("scan speed [m/s] &lt;&amp;&gt; &quot;quoted&quot;"), std::string::npos);
  EXPECT_EQ(occurrences(svg, "class=\"error-bar\""), 3u);
  EXPECT_EQ(occurrences(svg, "<g class=\"colour-bar\""), 1u);
  // A negative control: the checker does reject broken XML.
  EXPECT_NE(xml_problems("<svg><text>a & b</text></svg>"), "");
  // A log plot too.
  Plot l(Axis{"wall [s]", 0.1, 100, true}, Axis{"error [%]", 0.01, 10, true});
  l.scatter({0.5, 5, 50}, {0.05, 0.5, 5}, Style{}, "rung 1");
  EXPECT_EQ(xml_problems(l.svg()), "");
}

TEST(SvgPlot, TicksAreRoundMultiplesInsideTheRangeWithShortLabels) {
  const Axis speed{"v [m/s]", 0.34, 1.66};
  const auto t = ticks(speed);
  ASSERT_FALSE(t.empty());
  std::vector<std::string> labels;
  for (double v : t) {
    EXPECT_GE(v, speed.lo);
    EXPECT_LE(v, speed.hi);
    labels.push_back(tick_label(v, speed));
  }
  EXPECT_EQ(labels, (std::vector<std::string>{"0.4", "0.6", "0.8", "1.0", "1.2", "1.4", "1.6"}));
  const Axis power{"P [W]", -12, 260};
  std::vector<std::string> p;
  for (double v : ticks(power)) p.push_back(tick_label(v, power));
  EXPECT_EQ(p, (std::vector<std::string>{"0", "50", "100", "150", "200", "250"})) << "zero is 0, not -0";
  const Axis tiny{"depth [m]", 0, 4.5e-5};
  for (double v : ticks(tiny)) EXPECT_EQ(tick_label(v, tiny).find("0000"), std::string::npos) << tick_label(v, tiny);
  // Log: the decades over three or more of them, 1-2-5 over fewer.
  EXPECT_EQ(ticks(Axis{"", 0.05, 2000, true}), (std::vector<double>{0.1, 1, 10, 100, 1000}));
  const auto few = ticks(Axis{"", 8, 60, true});
  ASSERT_EQ(few.size(), 3u);
  EXPECT_DOUBLE_EQ(few[0], 10);
  EXPECT_DOUBLE_EQ(few[1], 20);
  EXPECT_DOUBLE_EQ(few[2], 50);
  const Axis narrow{"", 0.13, 0.19, true};  // between two multiples of its decade
  const auto inside = ticks(narrow);
  EXPECT_GE(inside.size(), 2u);
  for (double v : inside) EXPECT_TRUE(v >= narrow.lo && v <= narrow.hi) << v;
}

TEST(SvgPlot, AxisRangesCoverTheDataAndMapOntoTheFrame) {
  const Axis a = axis_for("v [m/s]", {0.4, 1.6, std::nan(""), 1.0}, false, 0.05);
  EXPECT_NEAR(a.lo, 0.4 - 0.06, 1e-12);
  EXPECT_NEAR(a.hi, 1.6 + 0.06, 1e-12);
  const Axis one = axis_for("", {200.0});
  EXPECT_NEAR(one.lo, 180, 1e-9);
  EXPECT_NEAR(one.hi, 220, 1e-9);
  const Axis lg = axis_for("", {-1.0, 0.0, 10.0, 1000.0}, true, 0.0);
  EXPECT_TRUE(lg.log);
  EXPECT_NEAR(lg.lo, 10, 1e-9) << "non-positive values are left out of a log range";
  EXPECT_NEAR(lg.hi, 1000, 1e-9);

  // Frame: x from 72 to width - 20, y from height - 48 up to 30 (svg_plot.hpp defaults).
  Plot p(Axis{"x", 0, 10}, Axis{"y", 100, 200}, "", 600, 400);
  EXPECT_DOUBLE_EQ(p.px_x(0), 72);
  EXPECT_DOUBLE_EQ(p.px_x(10), 580);
  EXPECT_DOUBLE_EQ(p.px_y(100), 352);
  EXPECT_DOUBLE_EQ(p.px_y(200), 30);
  EXPECT_TRUE(std::isnan(p.px_x(10.5)));
  p.scatter({5, 11, -1, 5}, {150, 150, 150, std::nan("")}, Style{});
  EXPECT_EQ(occurrences(p.svg(), "class=\"point\""), 1u) << "only the point inside both ranges";
  Plot l(Axis{"x", 1, 100, true}, Axis{"y", 0, 1});
  EXPECT_NEAR(l.px_x(10), 0.5 * (l.px_x(1) + l.px_x(100)), 1e-9) << "a decade is half of two decades";
}

TEST(RegimeBoundary, GridBoundaryLiesOnTheMidlinesBetweenRegimes) {
  // 2 x 2 grid: conduction at P = 200 W, lack of fusion at 100 W; boundary at P = 150 W.
  const Axis x{"v", 0.0, 2.0}, y{"P", 50.0, 250.0};
  const std::vector<BoundaryPoint> pts = {{0.5, 100, "lof"}, {1.5, 100, "lof"}, {0.5, 200, "c"}, {1.5, 200, "c"}};
  const auto seg = regime_boundary(pts, x, y, 100);
  ASSERT_FALSE(seg.empty());
  ASSERT_EQ(seg.size() % 4, 0u);
  double length = 0;
  for (std::size_t i = 0; i < seg.size(); i += 4) {
    EXPECT_NEAR(seg[i + 1], 150.0, 1e-9);
    EXPECT_NEAR(seg[i + 3], 150.0, 1e-9);
    length += std::abs(seg[i + 2] - seg[i]);
  }
  EXPECT_NEAR(length, 2.0, 1e-9) << "across the whole map";
  // One regime: nothing to draw.
  EXPECT_TRUE(regime_boundary({{0.5, 100, "c"}, {1.5, 200, "c"}}, x, y).empty());
  // On a log power axis the midline is the geometric mean: 10 W and 1000 W -> 100 W.
  const Axis ly{"P", 1.0, 10000.0, true};
  const auto lseg = regime_boundary({{1.0, 10, "n"}, {1.0, 1000, "c"}}, x, ly, 80);
  ASSERT_FALSE(lseg.empty());
  EXPECT_NEAR(lseg[1], 100.0, 1e-6);
}

}  // namespace
