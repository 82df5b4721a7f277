#include "solver/dem/discretise.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/dem/superquadric.hpp"

namespace lpbf::dem {

namespace {

struct Candidate {
  std::int64_t i, j, k;  // lattice index (wrapped when periodic)
  double g;              // gauge of the point in its grain (< 1)
  std::int32_t grain;
  bool operator<(const Candidate& o) const {
    if (i != o.i) return i < o.i;
    if (j != o.j) return j < o.j;
    if (k != o.k) return k < o.k;
    if (g != o.g) return g < o.g;
    return grain < o.grain;
  }
  bool same_point(const Candidate& o) const { return i == o.i && j == o.j && k == o.k; }
};

std::int64_t wrap(std::int64_t i, std::int64_t n) { return ((i % n) + n) % n; }

// Every lattice point inside any grain, one entry per (point, grain), sorted so that the
// first entry of each point is its owner.
std::vector<Candidate> candidates(const io::Bed& bed, double p) {
  if (!(p > 0) || !std::isfinite(p)) throw Error(fmt::format("discretise: spacing_m = {}, expected > 0", p));
  std::int64_t nx = 0, ny = 0;
  if (bed.periodic_sides) {
    nx = std::llround(bed.domain_size_m[0] / p);
    ny = std::llround(bed.domain_size_m[1] / p);
    if (std::abs(nx * p - bed.domain_size_m[0]) > 1e-6 * p || std::abs(ny * p - bed.domain_size_m[1]) > 1e-6 * p)
      throw Error(fmt::format("discretise: with periodic sides the tile {} x {} m must be a whole number of "
                              "spacings p = {} m",
                              bed.domain_size_m[0], bed.domain_size_m[1], p));
  }
  const auto n = static_cast<std::int64_t>(bed.size());
  std::vector<std::vector<Candidate>> per_grain(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t gi = 0; gi < n; ++gi) {
    const auto& ax = bed.semi_axes_m[gi];
    const Superquadric s{ax[0], ax[1], ax[2], bed.shape_m[gi]};
    const auto& q = bed.orientation[gi];
    const Eigen::Matrix3d R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    const Eigen::Vector3d c(bed.center_m[gi][0], bed.center_m[gi][1], bed.center_m[gi][2]);
    std::int64_t lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      // Exact half-extent of the rotated grain along world axis d: its support along e_d.
      const Eigen::Vector3d e_body = R.row(d).transpose();
      const double h = e_body.dot(support_point(s, e_body));
      lo[d] = static_cast<std::int64_t>(std::ceil((c[d] - h) / p - 0.5));
      hi[d] = static_cast<std::int64_t>(std::floor((c[d] + h) / p - 0.5));
    }
    lo[2] = std::max<std::int64_t>(lo[2], 0);  // z < 0 is the plate, not powder
    auto& out = per_grain[gi];
    for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
          const Eigen::Vector3d x((i + 0.5) * p, (j + 0.5) * p, (k + 0.5) * p);
          const Eigen::Vector3d body = R.transpose() * (x - c);
          const double F = inside_outside(s, body);
          if (F >= 0) continue;
          const double g = pow_pos(F + 1.0, 1.0 / s.m);
          out.push_back({nx ? wrap(i, nx) : i, ny ? wrap(j, ny) : j, k, g, static_cast<std::int32_t>(gi)});
        }
  }
  std::vector<Candidate> all;
  std::size_t total = 0;
  for (const auto& v : per_grain) total += v.size();
  all.reserve(total);
  for (const auto& v : per_grain) all.insert(all.end(), v.begin(), v.end());
  std::sort(all.begin(), all.end());
  return all;
}

template <class Visit>
std::vector<std::int32_t> assign(const io::Bed& bed, const std::vector<Candidate>& all, double p, Visit visit) {
  std::vector<std::int32_t> per_grain(bed.size(), 0);
  for (std::size_t e = 0; e < all.size(); ++e) {
    if (e > 0 && all[e].same_point(all[e - 1])) continue;
    ++per_grain[static_cast<std::size_t>(all[e].grain)];
    visit(all[e]);
  }
  for (std::size_t gi = 0; gi < bed.size(); ++gi)
    if (per_grain[gi] == 0)
      throw Error(fmt::format("discretise: grain {} (id {}) gets no particle at spacing {} m; expected a spacing "
                              "well below the grain size",
                              gi, bed.id[gi], p));
  return per_grain;
}

}  // namespace

ParticleCloud discretise(const io::Bed& bed, double spacing_m) {
  const auto all = candidates(bed, spacing_m);
  ParticleCloud cloud;
  const double p = spacing_m;
  cloud.per_grain = assign(bed, all, p, [&](const Candidate& c) {
    cloud.x_m.push_back((c.i + 0.5) * p);
    cloud.y_m.push_back((c.j + 0.5) * p);
    cloud.z_m.push_back((c.k + 0.5) * p);
    cloud.grain.push_back(c.grain);
  });
  cloud.volume_m3.resize(cloud.size());
  for (std::size_t e = 0; e < cloud.size(); ++e) {
    const auto gi = static_cast<std::size_t>(cloud.grain[e]);
    const auto& ax = bed.semi_axes_m[gi];
    cloud.volume_m3[e] = volume({ax[0], ax[1], ax[2], bed.shape_m[gi]}) / cloud.per_grain[gi];
  }
  return cloud;
}

std::size_t count_particles(const io::Bed& bed, double spacing_m) {
  const auto all = candidates(bed, spacing_m);
  std::size_t n = 0;
  assign(bed, all, spacing_m, [&](const Candidate&) { ++n; });
  return n;
}

}  // namespace lpbf::dem
