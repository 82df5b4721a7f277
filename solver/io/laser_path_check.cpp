#include "solver/io/laser_path_check.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::io {

namespace {

struct Point {
  double x, y;
};

// Points this many tile sizes beyond the tile are no longer a track near it but a unit mistake.
constexpr double kFarTileSizes = 100.0;

// Does the segment a-b meet the box [lo, hi]? Liang-Barsky clipping of the segment's parameter.
bool segment_meets_box(Point a, Point b, Point lo, Point hi) {
  double t0 = 0.0, t1 = 1.0;
  const double d[2] = {b.x - a.x, b.y - a.y};
  const double start[2] = {a.x, a.y}, low[2] = {lo.x, lo.y}, high[2] = {hi.x, hi.y};
  for (int axis = 0; axis < 2; ++axis) {
    if (d[axis] == 0.0) {
      if (start[axis] < low[axis] || start[axis] > high[axis]) return false;
      continue;
    }
    double ta = (low[axis] - start[axis]) / d[axis], tb = (high[axis] - start[axis]) / d[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

void check_laser_path(const nlohmann::json& s) {
  const auto& laser = s.at("laser");
  const auto& size = s.at("domain").at("size_m");
  const double size_x = size[0].get<double>(), size_y = size[1].get<double>();
  const std::string tile = fmt::format("[0, {:g}] x [0, {:g}] m", size_x, size_y);

  // The polyline the beam centre follows; a pattern stays inside its square, so the square's
  // outline stands for it.
  std::vector<Point> points;
  std::string key = "laser.path";
  if (const auto pattern = laser.at("pattern").get<std::string>(); !pattern.empty()) {
    const double side = laser.at("pattern_size_m").get<double>();
    const auto& o = laser.at("pattern_origin_m");
    const Point origin = o.is_null() ? Point{0.5 * (size_x - side), 0.5 * (size_y - side)}
                                     : Point{o[0].get<double>(), o[1].get<double>()};
    points = {origin, {origin.x + side, origin.y}, {origin.x + side, origin.y + side}, {origin.x, origin.y + side}, origin};
    key = fmt::format("laser.pattern \"{}\" (laser.pattern_origin_m, laser.pattern_size_m)", pattern);
  } else {
    for (const auto& p : laser.at("path")) points.push_back({p[0].get<double>(), p[1].get<double>()});
  }

  const double far = kFarTileSizes * std::max(size_x, size_y);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto [x, y] = points[i];
    if (!(x >= -far && x <= size_x + far && y >= -far && y <= size_y + far))
      throw Error(fmt::format("scene: {} point {} = ({:g}, {:g}) m is far outside the tile {}: expected coordinates "
                              "within {:g} tile sizes of it",
                              key, i + 1, x, y, tile, kFarTileSizes));
  }

  // The beam heats the tile when its centre comes within one 1/e^2 radius of it.
  const double r = 0.5 * laser.at("spot_diameter_m").get<double>();
  const Point lo{-r, -r}, hi{size_x + r, size_y + r};
  for (std::size_t i = 0; i + 1 < points.size(); ++i)
    if (segment_meets_box(points[i], points[i + 1], lo, hi)) return;
  if (points.size() == 1 && segment_meets_box(points[0], points[0], lo, hi)) return;
  throw Error(fmt::format("scene: {} never touches the tile {} (its centre stays farther than the beam radius {:g} m "
                          "from it): the laser would heat nothing; move the path onto the tile",
                          key, tile, r));
}

}  // namespace lpbf::io
