#pragma once
// Where a P-v map changes regime, from the simulated cases alone: every point of the map takes
// the regime of its nearest case (distances in units of each axis' range, so watts and metres
// per second weigh alike), and the boundary is where neighbouring cells disagree. On a grid
// design that is the staircase of midlines between cases of different regime.
#include <string>
#include <vector>

#include "campaign/report/svg_plot.hpp"

namespace lpbf::report {

struct BoundaryPoint {
  double x = 0, y = 0;
  std::string regime;
};

// Segments (x0, y0, x1, y1, ...) in data units over the axes' ranges, sampled on `cells` x
// `cells` cells; empty when fewer than two regimes are present.
std::vector<double> regime_boundary(const std::vector<BoundaryPoint>& points, const Axis& x, const Axis& y, int cells = 120);

}  // namespace lpbf::report
