#pragma once
// Where the laser is and whether it is on: one polyline traversed at constant speed from t = 0.
// The scene gives either laser.path (a polyline) or laser.pattern = "square_sawtooth", the
// reference paper's 15-segment exposure (Cummins et al. 2021, Figure 4; reading documented in
// scan_path.cpp and docs/laser-and-metrics.md).
#include <cstddef>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpbf::laser {

struct Point2 {
  double x, y;
};

// One straight leg of the path with the times the beam centre enters and leaves it.
struct ScanSegment {
  Point2 from, to;
  double start_s, end_s;
};

class ScanPath {
 public:
  // `vertices`: >= 2 points, consecutive points distinct. Throws lpbf::Error otherwise.
  ScanPath(std::vector<Point2> vertices, double speed_m_per_s, double cool_down_s);

  // Resolved scene (solver/io/scene.hpp): laser.path or laser.pattern, laser.speed_m_per_s,
  // laser.cool_down_s, and for the pattern laser.pattern_size_m / laser.pattern_origin_m
  // (unset origin: the pattern's square is centred in domain.size_m).
  static ScanPath from_scene(const nlohmann::json& resolved_scene);

  // The paper's exposure: outer square of side `side_m` with lower-left corner `origin`,
  // then an 11-leg sawtooth inside it; total length 14 * side_m (8.4 mm for 0.6 mm).
  static ScanPath square_sawtooth(Point2 origin, double side_m, double speed_m_per_s, double cool_down_s);

  bool on(double t_s) const { return t_s >= 0.0 && t_s < end_s_; }
  // Seconds of [t0_s, t1_s] during which the laser is on (books partial steps at the ends).
  double on_time_s(double t0_s, double t1_s) const;
  // Beam centre at t (clamped to the first / last vertex outside [0, end_s]).
  Point2 position(double t_s) const;
  // Unit direction of travel at t (of the last segment after the end).
  Point2 direction(double t_s) const;

  double end_s() const { return end_s_; }                      // end of exposure
  double total_s() const { return end_s_ + cool_down_s_; }     // simulated time
  double cool_down_s() const { return cool_down_s_; }
  double length_m() const { return end_s_ * speed_m_per_s_; }
  double speed_m_per_s() const { return speed_m_per_s_; }
  const std::vector<ScanSegment>& segments() const { return segments_; }

 private:
  std::size_t segment_at(double t_s) const;

  std::vector<ScanSegment> segments_;
  double speed_m_per_s_;
  double cool_down_s_;
  double end_s_ = 0.0;
};

}  // namespace lpbf::laser
