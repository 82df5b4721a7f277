#include "solver/laser/ray_tracer.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/core/kernels.hpp"
#include "solver/laser/fresnel.hpp"

namespace lpbf::laser {

RayTracer::RayTracer(const Beam& beam, const RayGridOptions& o)
    : beam_(beam),
      capture_m_(o.capture_radius_m),
      pitch_m_(o.pitch_m > 0.0 ? o.pitch_m : 0.5 * o.capture_radius_m),
      absorption_(o.absorption) {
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
  for (std::size_t i = 0; i < ray_dx_.size(); ++i)
    reach_m_ = std::max(reach_m_, std::hypot(ray_dx_[i], ray_dy_[i]));
  reach_m_ += capture_m_;
  if (absorption_ == Absorption::constant) {
    hit_.assign(ray_dx_.size(), -1);
    return;
  }
  eps_ = fresnel_epsilon_for_normal_absorptivity(beam.absorptivity);
  if (!(o.residual_fraction > 0.0 && o.residual_fraction < 1.0))
    throw Error(fmt::format("laser: laser.residual_power_fraction must be in (0, 1), got {}", o.residual_fraction));
  if (o.max_hits < 1 || o.max_hits > 65535)
    throw Error(fmt::format("laser: laser.max_reflections must be in [1, 65535], got {}", o.max_hits));
  if (!(o.incidence_deg >= 0.0 && o.incidence_deg <= 89.0))
    throw Error(fmt::format("laser: beam incidence must be in [0, 89] degrees, got {}", o.incidence_deg));
  residual_fraction_ = o.residual_fraction;
  max_hits_ = o.max_hits;
  normal_mode_ = o.normal;
  smoothing_m_ = o.normal_smoothing_m > 0.0 ? o.normal_smoothing_m : 1.3 * capture_m_;
  const double th = o.incidence_deg * std::numbers::pi / 180.0;
  dir_[0] = std::sin(th);
  dir_[1] = 0.0;
  dir_[2] = -std::cos(th);
  e1_[0] = std::cos(th);
  e1_[1] = 0.0;
  e1_[2] = std::sin(th);
  // Rays start upstream of the plane through the axis point by enough to clear the template.
  launch_back_m_ = std::tan(th) * rmax + capture_m_;
  const std::size_t slots = ray_dx_.size() * static_cast<std::size_t>(max_hits_);
  slot_id_.assign(slots, 0);
  slot_W_.assign(slots, 0.0);
  slot_count_.assign(ray_dx_.size(), 0);
  ray_end_W_.assign(ray_dx_.size(), 0.0);
  ray_end_.assign(ray_dx_.size(), 0);
}

void RayTracer::index(const double* x, const double* y, const double* z, std::size_t n) {
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("laser: {} particles exceed the ray tracer's 32-bit index", n));
  window_all_ = true;
  if (absorption_ == Absorption::fresnel) {
    index_grid(x, y, z, n);
    return;
  }
  index_columns(x, y, z, nullptr, n);
}

void RayTracer::index_near(const double* x, const double* y, const double* z, std::size_t n, Point2 centre,
                           double margin_m) {
  if (absorption_ == Absorption::fresnel) {
    index(x, y, z, n);
    return;
  }
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("laser: {} particles exceed the ray tracer's 32-bit index", n));
  // A particle further than the reach from every ray of every centre in the window is never hit.
  const double r = reach_m_ + margin_m;
  near_ids_.clear();
  for (std::size_t a = 0; a < n; ++a)
    if (std::abs(x[a] - centre.x) <= r && std::abs(y[a] - centre.y) <= r) near_ids_.push_back(static_cast<std::uint32_t>(a));
  window_all_ = false;
  window_centre_ = centre;
  window_margin_m_ = margin_m;
  index_columns(x, y, z, near_ids_.data(), near_ids_.size());
}

bool RayTracer::covers(Point2 centre) const {
  return window_all_ || (std::abs(centre.x - window_centre_.x) <= window_margin_m_ &&
                         std::abs(centre.y - window_centre_.y) <= window_margin_m_);
}

void RayTracer::index_columns(const double* x, const double* y, const double* z, const std::uint32_t* ids,
                              std::size_t n) {
  const auto id = [&](std::size_t k) { return ids ? ids[k] : static_cast<std::uint32_t>(k); };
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
  double xmin = x[id(0)], xmax = xmin, ymin = y[id(0)], ymax = ymin;
  for (std::size_t k = 1; k < n; ++k) {
    const std::uint32_t a = id(k);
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
  auto cell_of = [&](std::uint32_t a) {
    const auto ix = std::min(nx_ - 1, static_cast<std::int64_t>((x[a] - x0_) / cell_m_));
    const auto iy = std::min(ny_ - 1, static_cast<std::int64_t>((y[a] - y0_) / cell_m_));
    return static_cast<std::size_t>(iy * nx_ + ix);
  };
  for (std::size_t k = 0; k < n; ++k) ++cell_start_[cell_of(id(k)) + 1];
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t k = 0; k < n; ++k) sorted_id_[fill_[cell_of(id(k))]++] = id(k);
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
  if (absorption_ == Absorption::fresnel) return deposit_reflecting(centre, q_W, scale);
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

// ---- multiple reflection (Absorption::fresnel) ----

namespace lpbf::laser {

void RayTracer::index_grid(const double* x, const double* y, const double* z, std::size_t n) {
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("laser: {} particles exceed the ray tracer's 32-bit index", n));
  n_ = n;
  px_.assign(x, x + n);
  py_.assign(y, y + n);
  pz_.assign(z, z + n);
  if (n == 0) {
    gn_[0] = gn_[1] = gn_[2] = 0;
    g_start_.assign(1, 0);
    g_item_.clear();
    normal_state_.clear();
    return;
  }
  const double p = capture_m_;
  double lo[3] = {x[0], y[0], z[0]}, hi[3] = {x[0], y[0], z[0]};
  for (std::size_t a = 1; a < n; ++a) {
    const double c[3] = {x[a], y[a], z[a]};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], c[k]);
      hi[k] = std::max(hi[k], c[k]);
    }
  }
  z_top_m_ = hi[2] + p;
  // Cells of side >= 2p: a sphere's box then overlaps at most 2 x 2 x 2 of them; grown for sparse
  // sets so the table stays O(n).
  g_cell_m_ = 2.0 * p;
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      gn_[k] = static_cast<std::int64_t>((hi[k] - lo[k] + 2.0 * p) / g_cell_m_) + 1;
      cells *= static_cast<double>(gn_[k]);
    }
    if (cells <= 4.0 * static_cast<double>(n) + 1024.0) break;
    g_cell_m_ *= 2.0;
  }
  for (int k = 0; k < 3; ++k) {
    g0_[k] = lo[k] - p;
    g_hi_[k] = g0_[k] + static_cast<double>(gn_[k]) * g_cell_m_;
  }
  // A sphere's box is 2p <= one cell wide: it overlaps the cell of its low corner and at most
  // the next along each axis. Particles are counting-sorted by that base cell (with the three
  // "spills into the next" bits), then every cell gathers from the <= 8 base cells below it:
  // the cell lists come out in cell order, which keeps the memory traffic sequential (scattering
  // each particle into its 8 cells cost ~20x a constant index()). The order within a cell does
  // not matter: first_hit keeps the smallest (t, id) over the whole cell.
  const auto cells = static_cast<std::size_t>(gn_[0] * gn_[1] * gn_[2]);
  base_key_.resize(n);
  base_span_.resize(n);
  base_item_.resize(n);
  base_start_.assign(cells + 1, 0);
  std::size_t entries = 0;
  for (std::size_t a = 0; a < n; ++a) {
    const double c[3] = {x[a], y[a], z[a]};
    std::int64_t i0[3];
    std::uint8_t span = 0;
    for (int k = 0; k < 3; ++k) {
      i0[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((c[k] - p - g0_[k]) / g_cell_m_)), 0, gn_[k] - 1);
      const auto i1 = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((c[k] + p - g0_[k]) / g_cell_m_)), 0, gn_[k] - 1);
      if (i1 > i0[k]) span |= static_cast<std::uint8_t>(1u << k);
    }
    base_key_[a] = static_cast<std::uint32_t>((i0[2] * gn_[1] + i0[1]) * gn_[0] + i0[0]);
    base_span_[a] = span;
    entries += static_cast<std::size_t>(1 + (span & 1u)) * (1 + ((span >> 1) & 1u)) * (1 + ((span >> 2) & 1u));
    ++base_start_[base_key_[a] + 1];
  }
  for (std::size_t c = 1; c <= cells; ++c) base_start_[c] += base_start_[c - 1];
  fill_.assign(base_start_.begin(), base_start_.end() - 1);
  for (std::size_t a = 0; a < n; ++a) base_item_[fill_[base_key_[a]]++] = static_cast<std::uint32_t>(a);
  if (entries > std::numeric_limits<std::uint32_t>::max())
    throw Error(fmt::format("laser: {} particles exceed the ray tracer's 32-bit cell table", n));
  g_start_.resize(cells + 1);
  g_item_.resize(entries);
  std::size_t out = 0;
  for (std::int64_t k = 0; k < gn_[2]; ++k)
    for (std::int64_t j = 0; j < gn_[1]; ++j)
      for (std::int64_t i = 0; i < gn_[0]; ++i) {
        const auto c = static_cast<std::size_t>((k * gn_[1] + j) * gn_[0] + i);
        g_start_[c] = static_cast<std::uint32_t>(out);
        for (unsigned off = 0; off < 8; ++off) {   // bit k set: the base cell is one below along axis k
          const std::int64_t bi = i - (off & 1u), bj = j - ((off >> 1) & 1u), bk = k - ((off >> 2) & 1u);
          if (bi < 0 || bj < 0 || bk < 0) continue;
          const auto bc = static_cast<std::size_t>((bk * gn_[1] + bj) * gn_[0] + bi);
          for (std::uint32_t q = base_start_[bc]; q < base_start_[bc + 1]; ++q) {
            const std::uint32_t a = base_item_[q];
            if ((base_span_[a] & off) == off) g_item_[out++] = a;
          }
        }
      }
  g_start_[cells] = static_cast<std::uint32_t>(out);
  if (normal_mode_ == SurfaceNormal::sph) index_normal_grid();
}

void RayTracer::index_normal_grid() {
  // Colour gradient grad c_a = sum_b V_b grad_a W_ab with equal volumes (only its direction is
  // used): n_a = -grad c_a / |grad c_a|, pointing away from the material. Neighbours within the
  // kernel support come from a centre-binned grid of cells of the support's size.
  const std::size_t n = n_;
  const double support = sph::kKernelSupport * smoothing_m_;
  nb_lo_[0] = px_[0];
  nb_lo_[1] = py_[0];
  nb_lo_[2] = pz_[0];
  for (std::size_t a = 1; a < n; ++a) {
    nb_lo_[0] = std::min(nb_lo_[0], px_[a]);
    nb_lo_[1] = std::min(nb_lo_[1], py_[a]);
    nb_lo_[2] = std::min(nb_lo_[2], pz_[a]);
  }
  nb_cell_m_ = support;
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      nb_m_[k] = static_cast<std::int64_t>((g_hi_[k] - g0_[k]) / nb_cell_m_) + 1;
      cells *= static_cast<double>(nb_m_[k]);
    }
    if (cells <= 4.0 * static_cast<double>(n) + 1024.0) break;
    nb_cell_m_ *= 2.0;
  }
  nb_start_.assign(static_cast<std::size_t>(nb_m_[0] * nb_m_[1] * nb_m_[2]) + 1, 0);
  nb_item_.resize(n);
  nb_key_.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    nb_key_[a] = static_cast<std::uint32_t>((nb_cell(pz_[a], 2) * nb_m_[1] + nb_cell(py_[a], 1)) * nb_m_[0] + nb_cell(px_[a], 0));
    ++nb_start_[nb_key_[a] + 1];
  }
  for (std::size_t c = 1; c < nb_start_.size(); ++c) nb_start_[c] += nb_start_[c - 1];
  fill_.assign(nb_start_.begin(), nb_start_.end() - 1);
  for (std::size_t a = 0; a < n; ++a) nb_item_[fill_[nb_key_[a]]++] = static_cast<std::uint32_t>(a);
  nx_c_.resize(n);
  ny_c_.resize(n);
  nz_c_.resize(n);
  normal_state_.assign(n, 0);
}

void RayTracer::colour_normal(std::size_t a, double n[3]) const {
  std::atomic_ref<std::uint8_t> state(normal_state_[a]);
  if (state.load(std::memory_order_acquire) == 2) {
    n[0] = nx_c_[a];
    n[1] = ny_c_[a];
    n[2] = nz_c_[a];
    return;
  }
  const double h = smoothing_m_, support = sph::kKernelSupport * h, s2 = support * support;
  const std::int64_t c0 = nb_cell(px_[a], 0), c1 = nb_cell(py_[a], 1), c2 = nb_cell(pz_[a], 2);
  double g[3] = {0.0, 0.0, 0.0}, gabs = 0.0;
  for (std::int64_t k = std::max<std::int64_t>(0, c2 - 1); k <= std::min(nb_m_[2] - 1, c2 + 1); ++k)
    for (std::int64_t j = std::max<std::int64_t>(0, c1 - 1); j <= std::min(nb_m_[1] - 1, c1 + 1); ++j)
      for (std::int64_t i = std::max<std::int64_t>(0, c0 - 1); i <= std::min(nb_m_[0] - 1, c0 + 1); ++i) {
        const auto c = static_cast<std::size_t>((k * nb_m_[1] + j) * nb_m_[0] + i);
        for (std::uint32_t q = nb_start_[c]; q < nb_start_[c + 1]; ++q) {
          const std::uint32_t b = nb_item_[q];
          if (b == static_cast<std::uint32_t>(a)) continue;
          const double dx = px_[a] - px_[b], dy = py_[a] - py_[b], dz = pz_[a] - pz_[b];
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= s2 || r2 <= 0.0) continue;
          const double r = std::sqrt(r2), f = -sph::WendlandC2::dWdr(r, h) / r;   // -grad_a W_ab = f (x_a - x_b)
          g[0] += f * dx;
          g[1] += f * dy;
          g[2] += f * dz;
          gabs += f * r;
        }
      }
  const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  n[0] = n[1] = n[2] = 0.0;
  // Inside the material the gradient cancels: no surface there, the sphere normal stands in.
  if (len > 1e-3 * gabs && len > 0.0) {
    n[0] = g[0] / len;
    n[1] = g[1] / len;
    n[2] = g[2] / len;
  }
  // The first ray to get here stores it; a concurrent one keeps its own (identical) copy.
  std::uint8_t expected = 0;
  if (state.compare_exchange_strong(expected, 1, std::memory_order_relaxed)) {
    nx_c_[a] = n[0];
    ny_c_[a] = n[1];
    nz_c_[a] = n[2];
    state.store(2, std::memory_order_release);
  }
}

void RayTracer::surface_normal(std::size_t a, const double e[3], const double d[3], double n[3]) const {
  if (normal_mode_ == SurfaceNormal::sph && !normal_state_.empty()) {
    colour_normal(a, n);
    if (n[0] * d[0] + n[1] * d[1] + n[2] * d[2] < 0.0) return;
  }
  n[0] = e[0] - px_[a];
  n[1] = e[1] - py_[a];
  n[2] = e[2] - pz_[a];
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int k = 0; k < 3; ++k) n[k] /= len;
}

std::int64_t RayTracer::first_hit(const double o[3], const double d[3], std::int64_t skip, double* t_hit) const {
  if (n_ == 0) return -1;
  // Clip to the grid box (slabs).
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] != 0.0) {
      double ta = (g0_[k] - o[k]) / d[k], tb = (g_hi_[k] - o[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    } else if (o[k] < g0_[k] || o[k] > g_hi_[k]) {
      return -1;
    }
  }
  if (t0 > t1) return -1;
  std::int64_t c[3];
  int step[3];
  double t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const double pos = o[k] + t0 * d[k];
    c[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((pos - g0_[k]) / g_cell_m_)), 0, gn_[k] - 1);
    if (d[k] > 0.0) {
      step[k] = 1;
      t_max[k] = (g0_[k] + static_cast<double>(c[k] + 1) * g_cell_m_ - o[k]) / d[k];
      t_delta[k] = g_cell_m_ / d[k];
    } else if (d[k] < 0.0) {
      step[k] = -1;
      t_max[k] = (g0_[k] + static_cast<double>(c[k]) * g_cell_m_ - o[k]) / d[k];
      t_delta[k] = -g_cell_m_ / d[k];
    } else {
      step[k] = 0;
      t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    }
  }
  const double p2 = capture_m_ * capture_m_;
  double best_t = std::numeric_limits<double>::infinity();
  std::int64_t best = -1;
  for (;;) {
    const auto cell = static_cast<std::size_t>((c[2] * gn_[1] + c[1]) * gn_[0] + c[0]);
    for (std::uint32_t q = g_start_[cell]; q < g_start_[cell + 1]; ++q) {
      const std::uint32_t b = g_item_[q];
      if (static_cast<std::int64_t>(b) == skip) continue;
      const double ox = o[0] - px_[b], oy = o[1] - py_[b], oz = o[2] - pz_[b];
      const double cc = ox * ox + oy * oy + oz * oz - p2;
      if (cc <= 0.0) continue;   // the ray starts inside this sphere: it cannot enter it
      const double bb = ox * d[0] + oy * d[1] + oz * d[2];
      if (bb >= 0.0) continue;   // moving away from the centre from outside: no entry ahead
      const double disc = bb * bb - cc;
      if (disc < 0.0) continue;
      const double t = -bb - std::sqrt(disc);
      if (t < best_t || (t == best_t && static_cast<std::int64_t>(b) < best)) {
        best_t = t;
        best = b;
      }
    }
    // A hit inside this cell beats anything in later cells (every sphere a later entry point
    // belongs to is binned in the cell that point lies in).
    const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (best >= 0 && best_t <= t_max[k]) break;
    c[k] += step[k];
    if (c[k] < 0 || c[k] >= gn_[k]) break;
    t_max[k] += t_delta[k];
  }
  *t_hit = best_t;
  return best;
}

DepositResult RayTracer::deposit_reflecting(Point2 centre, double* q_W, double scale) const {
  const auto rays = static_cast<std::int64_t>(ray_dx_.size());
  const auto M = static_cast<std::size_t>(max_hits_);
#pragma omp parallel for schedule(dynamic, 64) if (rays > 512)
  for (std::int64_t i = 0; i < rays; ++i) {
    const double P0 = ray_power_W_[i] * scale, threshold = residual_fraction_ * P0;
    double P = P0;
    // Launch on the beam's cross-section plane through (centre, top of the spheres), moved upstream.
    double o[3], d[3] = {dir_[0], dir_[1], dir_[2]};
    o[0] = centre.x + ray_dx_[i] * e1_[0] - launch_back_m_ * d[0];
    o[1] = centre.y + ray_dy_[i] - launch_back_m_ * d[1];
    o[2] = z_top_m_ + ray_dx_[i] * e1_[2] - launch_back_m_ * d[2];
    std::size_t count = 0;
    std::uint8_t end = 0;
    std::int64_t skip = -1;
    const std::size_t base = static_cast<std::size_t>(i) * M;
    for (;;) {
      double t = 0.0;
      const std::int64_t a = first_hit(o, d, skip, &t);
      if (a < 0) {
        end = count ? 1 : 0;
        break;
      }
      const double e[3] = {o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]};
      double nrm[3];
      surface_normal(static_cast<std::size_t>(a), e, d, nrm);
      const double dn = nrm[0] * d[0] + nrm[1] * d[1] + nrm[2] * d[2];
      const double absorbed = fresnel_absorptivity(-dn, eps_) * P;
      slot_id_[base + count] = static_cast<std::uint32_t>(a);
      slot_W_[base + count] = absorbed;
      ++count;
      P -= absorbed;
      if (P < threshold) {
        end = 2;
        break;
      }
      if (count == M) {
        end = 3;
        break;
      }
      // Specular reflection about the normal, renormalised against drift over many bounces.
      for (int k = 0; k < 3; ++k) d[k] -= 2.0 * dn * nrm[k];
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (int k = 0; k < 3; ++k) {
        d[k] /= len;
        o[k] = e[k];
      }
      skip = a;
    }
    slot_count_[i] = static_cast<std::uint16_t>(count);
    ray_end_W_[i] = P;
    ray_end_[i] = end;
  }
  // Serial accumulation in ray order: reproducible for any thread count.
  long double absorbed = 0.0L, missed = 0.0L, out = 0.0L, residual = 0.0L;
  DepositResult r;
  for (std::int64_t i = 0; i < rays; ++i) {
    const std::size_t base = static_cast<std::size_t>(i) * M, cnt = slot_count_[i];
    for (std::size_t j = 0; j < cnt; ++j) {
      q_W[slot_id_[base + j]] += slot_W_[base + j];
      absorbed += slot_W_[base + j];
    }
    r.hits += cnt;
    r.max_hits_of_a_ray = std::max(r.max_hits_of_a_ray, cnt);
    if (cnt > 0) ++r.rays_hit;
    switch (ray_end_[i]) {
      case 0: missed += ray_end_W_[i]; break;
      case 1: out += ray_end_W_[i]; break;
      case 3: ++r.rays_hit_limited; [[fallthrough]];
      default: residual += ray_end_W_[i]; break;
    }
  }
  r.incident_W = beam_.power_W * scale;
  r.absorbed_W = static_cast<double>(absorbed);
  r.missed_W = static_cast<double>(missed);
  r.reflected_out_W = static_cast<double>(out);
  r.residual_W = static_cast<double>(residual);
  r.rays = static_cast<std::size_t>(rays);
  return r;
}

}  // namespace lpbf::laser
