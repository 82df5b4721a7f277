#include "solver/dem/bed_stats.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "solver/dem/superquadric.hpp"
#include "solver/dem/world.hpp"

namespace lpbf::dem {

namespace {

struct Posed {
  Superquadric s;
  Eigen::Matrix3d R;
  Eigen::Vector3d c;
};

Posed posed(const io::Bed& bed, std::size_t i) {
  const auto& ax = bed.semi_axes_m[i];
  const auto& q = bed.orientation[i];
  return {{ax[0], ax[1], ax[2], bed.shape_m[i]},
          Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix(),
          Eigen::Vector3d(bed.center_m[i][0], bed.center_m[i][1], bed.center_m[i][2])};
}

// World-axis half extents of a posed grain (support along each axis).
Eigen::Vector3d half_extent(const Posed& p) {
  Eigen::Vector3d h;
  for (int d = 0; d < 3; ++d) {
    const Eigen::Vector3d e = p.R.row(d).transpose();
    h[d] = e.dot(support_point(p.s, e));
  }
  return h;
}

}  // namespace

double packing_fraction(const io::Bed& bed, std::array<double, 2> x, std::array<double, 2> y, std::array<double, 2> z) {
  const double window = (x[1] - x[0]) * (y[1] - y[0]) * (z[1] - z[0]);
  if (!(window > 0)) return 0;
  const double L[2] = {bed.domain_size_m[0], bed.domain_size_m[1]};
  const std::array<double, 2> lim[3] = {x, y, z};
  // inside the window along axis d, wrapping x and y with periodic sides
  auto inside = [&](double v, int d) {
    if (bed.periodic_sides && d < 2) {
      v -= L[d] * std::floor((v - lim[d][0]) / L[d]);
    }
    return v >= lim[d][0] && v <= lim[d][1];
  };
  double solid = 0;
  for (std::size_t i = 0; i < bed.size(); ++i) {
    const Posed p = posed(bed, i);
    const Eigen::Vector3d h = half_extent(p);
    const double V = volume(p.s);
    bool all_in = true, any_in = true;
    for (int d = 0; d < 3; ++d) {
      const bool wraps = bed.periodic_sides && d < 2;
      if (wraps && lim[d][0] <= 0 && lim[d][1] >= L[d]) continue;  // the window spans the period
      double c = p.c[d];
      if (wraps) c -= L[d] * std::floor((c - lim[d][0]) / L[d]);
      all_in = all_in && c - h[d] >= lim[d][0] && c + h[d] <= lim[d][1];
      if (!wraps && (c + h[d] < lim[d][0] || c - h[d] > lim[d][1])) any_in = false;
    }
    if (!any_in) continue;
    if (all_in) {
      solid += V;
      continue;
    }
    constexpr int n = 24;
    std::size_t in_grain = 0, in_both = 0;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int c = 0; c < n; ++c) {
          const Eigen::Vector3d u(p.s.a * (-1 + (2 * a + 1.0) / n), p.s.b * (-1 + (2 * b + 1.0) / n),
                                  p.s.c * (-1 + (2 * c + 1.0) / n));
          if (inside_outside(p.s, u) >= 0) continue;
          ++in_grain;
          const Eigen::Vector3d w = p.c + p.R * u;
          in_both += inside(w.x(), 0) && inside(w.y(), 1) && inside(w.z(), 2);
        }
    if (in_grain) solid += V * static_cast<double>(in_both) / static_cast<double>(in_grain);
  }
  return solid / window;
}

double layer_packing_fraction(const io::Bed& bed) {
  return packing_fraction(bed, {0, bed.domain_size_m[0]}, {0, bed.domain_size_m[1]}, {0, bed.layer_height_m});
}

Extent vertical_extent(const io::Bed& bed) {
  Extent e{HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (std::size_t i = 0; i < bed.size(); ++i) {
    const Posed p = posed(bed, i);
    const double hz = half_extent(p).z();
    e.lowest_m = std::min(e.lowest_m, p.c.z() - hz);
    e.highest_m = std::max(e.highest_m, p.c.z() + hz);
    e.highest_center_m = std::max(e.highest_center_m, p.c.z());
  }
  if (bed.size() == 0) e = {};
  return e;
}

double max_overlap_rel(const io::Bed& bed) {
  Domain d;
  // Side walls do not belong to the bed (a cut-out tile has grains across its edges).
  d.x = {0, bed.domain_size_m[0], bed.periodic_sides, !bed.periodic_sides};
  d.y = {0, bed.domain_size_m[1], bed.periodic_sides, !bed.periodic_sides};
  d.gravity.setZero();
  ContactLaw law;
  law.stiffness_N_per_m = 1;  // geometry only: the forces are not used
  World w(d, law, bed.density_kg_per_m3);
  for (std::size_t i = 0; i < bed.size(); ++i) {
    const auto& q = bed.orientation[i];
    const Posed p = posed(bed, i);
    w.add({p.s, p.c, Eigen::Quaterniond(q[0], q[1], q[2], q[3]), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
           bed.id[i]});
  }
  w.evaluate_contacts();
  return w.max_overlap_rel();
}

}  // namespace lpbf::dem
