#include "campaign/report/regime_boundary.hpp"

#include <algorithm>
#include <iterator>
#include <limits>
#include <set>

namespace lpbf::report {

std::vector<double> regime_boundary(const std::vector<BoundaryPoint>& points, const Axis& ax, const Axis& ay, int n) {
  std::set<std::string> regimes;
  for (const auto& p : points) regimes.insert(p.regime);
  if (regimes.size() < 2 || n < 2 || !(ax.hi > ax.lo) || !(ay.hi > ay.lo)) return {};
  // label[i][j]: index of the nearest point's regime at cell (i, j) (i along x).
  std::vector<int> label(static_cast<std::size_t>(n) * n);
  std::vector<std::string> names(regimes.begin(), regimes.end());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double cx = (i + 0.5) / n, cy = (j + 0.5) / n;
      double best = std::numeric_limits<double>::infinity();
      int which = 0;
      for (const auto& p : points) {
        const double dx = axis_fraction(ax, p.x) - cx, dy = axis_fraction(ay, p.y) - cy, d = dx * dx + dy * dy;
        if (d < best) {
          best = d;
          which = static_cast<int>(std::distance(names.begin(), std::find(names.begin(), names.end(), p.regime)));
        }
      }
      label[static_cast<std::size_t>(i) * n + j] = which;
    }
  const auto at = [&](int i, int j) { return label[static_cast<std::size_t>(i) * n + j]; };
  const auto X = [&](double u) { return axis_value(ax, u / n); };
  const auto Y = [&](double u) { return axis_value(ay, u / n); };
  std::vector<double> seg;
  // Vertical edges between columns i and i + 1, merged along runs of j.
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j < n;) {
      if (at(i, j) == at(i + 1, j)) {
        ++j;
        continue;
      }
      const int j0 = j;
      while (j < n && at(i, j) != at(i + 1, j)) ++j;
      seg.insert(seg.end(), {X(i + 1), Y(j0), X(i + 1), Y(j)});
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i < n;) {
      if (at(i, j) == at(i, j + 1)) {
        ++i;
        continue;
      }
      const int i0 = i;
      while (i < n && at(i, j) != at(i, j + 1)) ++i;
      seg.insert(seg.end(), {X(i0), Y(j + 1), X(i), Y(j + 1)});
    }
  return seg;
}

}  // namespace lpbf::report
