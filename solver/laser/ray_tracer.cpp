#include "solver/laser/ray_tracer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::laser {

RayTracer::RayTracer(const Beam& beam, const RayGridOptions& o)
    : beam_(beam), capture_m_(o.capture_radius_m), pitch_m_(o.pitch_m > 0.0 ? o.pitch_m : 0.5 * o.capture_radius_m) {
  if (!(beam.radius_m > 0.0)) throw Error(fmt::format("laser: beam radius must be > 0, got {}", beam.radius_m));
  if (!(beam.power_W >= 0.0)) throw Error(fmt::format("laser: power must be >= 0, got {}", beam.power_W));
  if (!(capture_m_ > 0.0)) throw Error(fmt::format("laser: ray capture radius must be > 0, got {}", capture_m_));
  if (!(o.extent_radii >= 1.0)) throw Error(fmt::format("laser: ray extent must be >= 1 radius, got {}", o.extent_radii));
  const double w = beam.radius_m, rmax = o.extent_radii * w;
  const auto half = static_cast<std::int64_t>(std::floor(rmax / pitch_m_));
  if (half > 4000)
    throw Error(fmt::format("laser: ray pitch {:g} m is too fine for a {:g} m beam (more than 5e7 rays)", pitch_m_, w));
  // Midpoint rule on a grid centred on the beam axis (symmetric, so the centroid is exact);
  // weights summed in long double so the renormalised powers add up to P to round-off.
  long double sum = 0.0L;
  for (std::int64_t j = -half; j <= half; ++j)
    for (std::int64_t i = -half; i <= half; ++i) {
      const double dx = i * pitch_m_, dy = j * pitch_m_, r2 = dx * dx + dy * dy;
      if (r2 > rmax * rmax) continue;
      const double wgt = std::exp(-2.0 * r2 / (w * w));
      ray_dx_.push_back(dx);
      ray_dy_.push_back(dy);
      ray_power_W_.push_back(wgt);
      sum += wgt;
    }
  for (double& p : ray_power_W_) p = static_cast<double>(beam.power_W * static_cast<long double>(p) / sum);
  hit_.assign(ray_dx_.size(), -1);
}

void RayTracer::index(const double* x, const double* y, const double* z, std::size_t n) {
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("laser: {} particles exceed the ray tracer's 32-bit index", n));
  n_ = n;
  sorted_id_.resize(n);
  sx_.resize(n);
  sy_.resize(n);
  sz_.resize(n);
  if (n == 0) {
    nx_ = ny_ = 0;
    cell_start_.assign(1, 0);
    return;
  }
  double xmin = x[0], xmax = x[0], ymin = y[0], ymax = y[0];
  for (std::size_t a = 1; a < n; ++a) {
    xmin = std::min(xmin, x[a]);
    xmax = std::max(xmax, x[a]);
    ymin = std::min(ymin, y[a]);
    ymax = std::max(ymax, y[a]);
  }
  // Cells no smaller than the capture radius (a ray then tests at most 3 x 3 columns); grown for
  // sparse sets so the table stays O(n).
  cell_m_ = capture_m_;
  for (;;) {
    nx_ = static_cast<std::int64_t>((xmax - xmin) / cell_m_) + 1;
    ny_ = static_cast<std::int64_t>((ymax - ymin) / cell_m_) + 1;
    if (static_cast<double>(nx_) * static_cast<double>(ny_) <= 4.0 * static_cast<double>(n) + 1024.0) break;
    cell_m_ *= 2.0;
  }
  x0_ = xmin;
  y0_ = ymin;
  cell_start_.assign(static_cast<std::size_t>(nx_ * ny_) + 1, 0);
  auto cell_of = [&](std::size_t a) {
    const auto ix = std::min(nx_ - 1, static_cast<std::int64_t>((x[a] - x0_) / cell_m_));
    const auto iy = std::min(ny_ - 1, static_cast<std::int64_t>((y[a] - y0_) / cell_m_));
    return static_cast<std::size_t>(iy * nx_ + ix);
  };
  for (std::size_t a = 0; a < n; ++a) ++cell_start_[cell_of(a) + 1];
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t a = 0; a < n; ++a) sorted_id_[fill_[cell_of(a)]++] = static_cast<std::uint32_t>(a);
  // Highest first within a column: a ray's search in a column stops at the first particle that
  // cannot beat the best hit so far.
  for (std::size_t c = 0; c + 1 < cell_start_.size(); ++c)
    std::sort(sorted_id_.begin() + cell_start_[c], sorted_id_.begin() + cell_start_[c + 1],
              [&](std::uint32_t a, std::uint32_t b) { return z[a] > z[b] || (z[a] == z[b] && a < b); });
  for (std::size_t k = 0; k < n; ++k) {
    sx_[k] = x[sorted_id_[k]];
    sy_[k] = y[sorted_id_[k]];
    sz_[k] = z[sorted_id_[k]];
  }
}

std::int64_t RayTracer::trace(double X, double Y) const {
  if (n_ == 0) return -1;
  const double p = capture_m_, p2 = p * p;
  const auto cell_index = [&](double v, double v0, std::int64_t nmax) {
    // Clamped as a double first: a ray far off the domain must not overflow the cast.
    return static_cast<std::int64_t>(std::clamp(std::floor((v - v0) / cell_m_), -1.0, static_cast<double>(nmax)));
  };
  const std::int64_t ix0 = std::max<std::int64_t>(0, cell_index(X - p, x0_, nx_));
  const std::int64_t ix1 = std::min<std::int64_t>(nx_ - 1, cell_index(X + p, x0_, nx_));
  const std::int64_t iy0 = std::max<std::int64_t>(0, cell_index(Y - p, y0_, ny_));
  const std::int64_t iy1 = std::min<std::int64_t>(ny_ - 1, cell_index(Y + p, y0_, ny_));
  double best_h = -std::numeric_limits<double>::infinity();
  std::int64_t best = -1;
  const auto scan_column = [&](std::int64_t ix, std::int64_t iy) {
    const auto c = static_cast<std::size_t>(iy * nx_ + ix);
    for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      if (sz_[k] + p <= best_h) break;   // sorted by z: nothing lower in this column can win
      const double dx = sx_[k] - X, dy = sy_[k] - Y, d2 = dx * dx + dy * dy;
      if (d2 > p2) continue;
      const double h = sz_[k] + std::sqrt(p2 - d2);   // where the ray enters the capture sphere
      if (h > best_h || (h == best_h && sorted_id_[k] < best)) {
        best_h = h;
        best = static_cast<std::int64_t>(sorted_id_[k]);
      }
    }
  };
  // The ray's own column first: it nearly always holds the hit, and then every other column is
  // left after one or two particles instead of being scanned to the bottom.
  const std::int64_t cx = cell_index(X, x0_, nx_), cy = cell_index(Y, y0_, ny_);
  const bool inside = cx >= 0 && cx < nx_ && cy >= 0 && cy < ny_;
  if (inside) scan_column(cx, cy);
  for (std::int64_t iy = iy0; iy <= iy1; ++iy)
    for (std::int64_t ix = ix0; ix <= ix1; ++ix)
      if (!inside || ix != cx || iy != cy) scan_column(ix, iy);
  return best;
}

DepositResult RayTracer::deposit(Point2 centre, double* q_W, double scale) const {
  const auto rays = static_cast<std::int64_t>(ray_dx_.size());
#pragma omp parallel for schedule(static) if (rays > 512)
  for (std::int64_t i = 0; i < rays; ++i) hit_[i] = trace(centre.x + ray_dx_[i], centre.y + ray_dy_[i]);
  // Serial accumulation: many rays hit one particle, and a fixed order keeps runs reproducible.
  long double absorbed = 0.0L, missed = 0.0L;
  std::size_t hits = 0;
  const double A = beam_.absorptivity;
  for (std::int64_t i = 0; i < rays; ++i) {
    const double p = ray_power_W_[i] * scale;
    if (hit_[i] >= 0) {
      q_W[hit_[i]] += A * p;
      absorbed += A * p;
      ++hits;
    } else {
      missed += p;
    }
  }
  DepositResult r;
  r.incident_W = beam_.power_W * scale;
  r.absorbed_W = static_cast<double>(absorbed);
  r.missed_W = static_cast<double>(missed);
  r.rays = static_cast<std::size_t>(rays);
  r.rays_hit = hits;
  return r;
}

}  // namespace lpbf::laser
