#include "solver/laser/scan_path.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::laser {

ScanPath::ScanPath(std::vector<Point2> vertices, double speed_m_per_s, double cool_down_s)
    : speed_m_per_s_(speed_m_per_s), cool_down_s_(cool_down_s) {
  if (!(speed_m_per_s > 0.0) || !std::isfinite(speed_m_per_s))
    throw Error(fmt::format("scan path: laser.speed_m_per_s must be > 0, got {}", speed_m_per_s));
  if (!(cool_down_s >= 0.0))
    throw Error(fmt::format("scan path: laser.cool_down_s must be >= 0, got {}", cool_down_s));
  if (vertices.size() < 2)
    throw Error(fmt::format("scan path: laser.path needs at least two points, got {}", vertices.size()));
  double t = 0.0;
  for (std::size_t k = 1; k < vertices.size(); ++k) {
    const Point2 a = vertices[k - 1], b = vertices[k];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (!std::isfinite(len)) throw Error(fmt::format("scan path: laser.path point {} is not finite", k));
    // A zero-length leg has no direction and would make the time lookup ambiguous.
    if (!(len > 0.0))
      throw Error(fmt::format("scan path: laser.path points {} and {} coincide ({}, {})", k - 1, k, a.x, a.y));
    segments_.push_back({a, b, t, t + len / speed_m_per_s});
    t += len / speed_m_per_s;
  }
  end_s_ = t;
}

// Reading of the reference paper's exposure (Cummins et al. 2021, section 3 and Figure 4; the
// figure itself is not available, only its text): "a complex sequence of fifteen segments ... The
// first four segments form an outer bounding square ... The next eleven segments ... create a
// sawtooth pattern within the region bordered by the outer square"; 0.6 m/s, traversal 14 ms.
// Time marks in the text: point 1 (end of segment 1) at t = 1 ms, the square complete at 4 ms
// (so each side takes 1 ms: side = 0.6 mm), six segments complete at ~6 ms, the laser on the 9th
// and 12th legs at ~9 and ~12 ms, done at 14 ms. Hence the 11 sawtooth legs take 10 ms = 10 sides
// of length in total: equal legs of 10/11 side.
// Orientation: at 4 ms "the top side ... is still ... melted" (the side just finished), and at
// 6 ms the sawtooth has reheated the left side while the other three have cooled; at 9 ms the
// right side is yet to be remelted. So the square is traversed counter-clockwise starting at the
// top-left corner (down the left side, along the bottom, up the right side, back along the top),
// and the sawtooth starts at the top-left corner where the square ends, zig-zagging down/up
// between the top side and a line h below it while advancing s/11 in x per leg, ending on the
// right side. A leg of length 10s/11 advancing s/11 spans h = s sqrt(99)/11 = 0.9045 s
// (the paper: ~90 % of the square's interior dissolved at 14 ms). Total length 4s + 10s = 14 s.
ScanPath ScanPath::square_sawtooth(Point2 o, double s, double speed_m_per_s, double cool_down_s) {
  if (!(s > 0.0)) throw Error(fmt::format("scan path: laser.pattern_size_m must be > 0, got {}", s));
  constexpr int legs = 11;
  const double h = s * std::sqrt(99.0) / legs;
  std::vector<Point2> v = {{o.x, o.y + s}, {o.x, o.y}, {o.x + s, o.y}, {o.x + s, o.y + s}, {o.x, o.y + s}};
  for (int k = 1; k <= legs; ++k) v.push_back({o.x + s * k / legs, (k % 2) ? o.y + s - h : o.y + s});
  return ScanPath(std::move(v), speed_m_per_s, cool_down_s);
}

ScanPath ScanPath::from_scene(const nlohmann::json& scene) {
  const auto& laser = scene.at("laser");
  const double speed = laser.at("speed_m_per_s").get<double>();
  const double cool = laser.at("cool_down_s").get<double>();
  const std::string pattern = laser.at("pattern").get<std::string>();
  if (pattern == "square_sawtooth") {
    const double s = laser.at("pattern_size_m").get<double>();
    Point2 origin{};
    const auto& o = laser.at("pattern_origin_m");
    if (o.is_null()) {
      const auto& size = scene.at("domain").at("size_m");
      origin = {0.5 * (size[0].get<double>() - s), 0.5 * (size[1].get<double>() - s)};
    } else {
      origin = {o[0].get<double>(), o[1].get<double>()};
    }
    return square_sawtooth(origin, s, speed, cool);
  }
  if (!pattern.empty()) throw Error(fmt::format("scan path: unknown laser.pattern \"{}\"", pattern));
  std::vector<Point2> v;
  for (const auto& p : laser.at("path")) v.push_back({p[0].get<double>(), p[1].get<double>()});
  return ScanPath(std::move(v), speed, cool);
}

double ScanPath::on_time_s(double t0_s, double t1_s) const {
  return std::max(0.0, std::min(t1_s, end_s_) - std::max(t0_s, 0.0));
}

std::size_t ScanPath::segment_at(double t_s) const {
  // First segment whose end is beyond t; the last one at or after the end.
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), t_s,
                                   [](double t, const ScanSegment& s) { return t < s.end_s; });
  return it == segments_.end() ? segments_.size() - 1 : static_cast<std::size_t>(it - segments_.begin());
}

Point2 ScanPath::position(double t_s) const {
  if (t_s <= 0.0) return segments_.front().from;
  if (t_s >= end_s_) return segments_.back().to;
  const ScanSegment& s = segments_[segment_at(t_s)];
  const double f = (t_s - s.start_s) / (s.end_s - s.start_s);
  return {s.from.x + f * (s.to.x - s.from.x), s.from.y + f * (s.to.y - s.from.y)};
}

Point2 ScanPath::direction(double t_s) const {
  const ScanSegment& s = segments_[t_s <= 0.0 ? 0 : segment_at(t_s)];
  const double len = std::hypot(s.to.x - s.from.x, s.to.y - s.from.y);
  return {(s.to.x - s.from.x) / len, (s.to.y - s.from.y) / len};
}

}  // namespace lpbf::laser
