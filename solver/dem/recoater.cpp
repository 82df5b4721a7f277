#include "solver/dem/recoater.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::dem {

namespace {

// The teeth of one rake whose back face is at x = x_back. A tooth may reach past y = width:
// the world's periodic images of boxes wrap it (splitting it would count its seam twice).
std::vector<KinematicBox> rake_boxes(const RakeSpec& r, bool toothed, double shift_y, double x_back, double width,
                                     double z_bottom, double z_top) {
  std::vector<KinematicBox> out;
  auto add = [&](double y0, double y1) {
    KinematicBox b;
    b.lo = Eigen::Vector3d(x_back, y0, z_bottom);
    b.hi = Eigen::Vector3d(x_back + r.thickness_m, y1, z_top);
    b.velocity = Eigen::Vector3d(r.speed_m_per_s, 0, 0);
    out.push_back(b);
  };
  if (!toothed) {
    add(0, width);
    return out;
  }
  const double period = r.tooth_width_m + r.tooth_gap_m;
  const auto periods = static_cast<int>(std::llround(width / period));
  for (int k = 0; k < periods; ++k) {
    const double y0 = std::fmod(k * period + shift_y, width);
    add(y0, y0 + r.tooth_width_m);
  }
  return out;
}

}  // namespace

World rake(const RainSpec& base, const RakeSpec& r, BuildReport& report) {
  const double Lx = base.domain.x.length(), Ly = base.domain.y.length();
  const double H = base.layer_height_m, dmax = base.powder.diameter_max_m;
  const bool toothed = r.recoater == "double_toothed";
  if (!toothed && r.recoater != "blade")
    throw Error(fmt::format("powder.recoater = \"{}\": expected \"double_toothed\" or \"blade\"", r.recoater));
  if (toothed) {
    const double period = r.tooth_width_m + r.tooth_gap_m;
    const double n = Ly / period;
    if (std::abs(n - std::round(n)) > 1e-6 || std::round(n) < 1)
      throw Error(fmt::format("bed: a toothed rake needs the tile width domain.size_m[1] = {:g} m to be a whole number "
                              "of tooth periods (powder.rake_tooth_width_m + powder.rake_tooth_gap_m = {:g} m)",
                              Ly, period));
  }
  // Heap: heap_factor layers' worth of powder, rained into a box in front of the tile.
  const double v_mean = mean_grain_volume(base.powder);
  const double layer_grains = 0.6 * Lx * Ly * H / v_mean;
  const auto n_heap = static_cast<std::size_t>(std::ceil(r.heap_factor * layer_grains));
  const double heap_height = std::max(3 * H, 4 * dmax);
  const double heap_length = std::max(2 * release_pitch(base.powder), n_heap * v_mean / (0.6 * Ly * heap_height));
  const double overflow = 3 * dmax;
  Domain d = base.domain;
  d.y = {0, Ly, true};
  d.x = {-heap_length - r.spacing_m - 2 * r.thickness_m - dmax, Lx + overflow + r.thickness_m + 2 * dmax, false};

  // Stiffness for the faster of rain impact and rake speed.
  const double top_guess = heap_height / 0.25;  // release lattice holds ~0.25 by volume
  const double v = std::max(r.speed_m_per_s, std::sqrt(2 * d.gravity.norm() * top_guess));
  ContactLaw law = base.law;
  if (!(law.stiffness_N_per_m > 0))
    law.stiffness_N_per_m = stiffness_for_overlap(base.powder, base.density_kg_per_m3, v, base.max_overlap_rel);
  World w(d, law, base.density_kg_per_m3);
  w.set_parallel_min_grains(base.parallel_min_grains);
  Rng rng(base.seed);
  const double gap = 0.05 * dmax;
  const double top = release_grains(w, base.powder, n_heap, {-heap_length, 0, 0, Ly, d.plate_z + gap}, rng, 0);
  // heap box walls: rake 1's position behind, a gate in front
  const double z_top = top + 2 * dmax;
  KinematicBox back, gate;
  back.lo = Eigen::Vector3d(-heap_length - r.thickness_m, 0, d.plate_z);
  back.hi = Eigen::Vector3d(-heap_length, Ly, z_top);
  gate.lo = Eigen::Vector3d(0, 0, d.plate_z);
  gate.hi = Eigen::Vector3d(r.thickness_m, Ly, z_top);
  w.boxes = {back, gate};
  w.set_time_step(w.stable_time_step(base.steps_per_contact));
  report.released = n_heap;
  report.time_step_s = w.time_step();
  report.stiffness_N_per_m = law.stiffness_N_per_m;
  settle(w, base.settle, std::sqrt(2 * (top - d.plate_z) / d.gravity.norm()), report);

  // Rakes: rake 1 where the back wall was, rake 2 one spacing behind; teeth end at H.
  const double period = r.tooth_width_m + r.tooth_gap_m;
  w.boxes = rake_boxes(r, toothed, 0.0, -heap_length - r.thickness_m, Ly, d.plate_z + H, z_top);
  if (toothed) {
    const auto second = rake_boxes(r, true, 0.5 * period, -heap_length - r.thickness_m - r.spacing_m, Ly,
                                   d.plate_z + H, z_top);
    w.boxes.insert(w.boxes.end(), second.begin(), second.end());
  }
  // Until the last rake's back face has passed the overflow.
  const double travel = (toothed ? r.spacing_m : 0.0) + heap_length + r.thickness_m + Lx + overflow;
  const double t_end = w.time() + travel / r.speed_m_per_s;
  constexpr int kChunk = 200;
  while (w.time() < t_end) {
    w.step(kChunk);
    report.steps += kChunk;
    w.remove_if([&](std::size_t i) { return w.x[i].x() > Lx + overflow; });
  }
  w.boxes.clear();
  settle(w, base.settle, 5e-4, report);
  w.remove_if([&](std::size_t i) { return w.x[i].x() < 0 || w.x[i].x() >= Lx; });
  report.simulated_s = w.time();
  return w;
}

}  // namespace lpbf::dem
