#include "solver/sph/wcsph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "solver/base/parallel.hpp"

namespace lpbf::sph {

double tait_density(double p, double rho0, double B) { return rho0 * std::pow(1.0 + p / B, 1.0 / 7.0); }

double lattice_gradient_moment(KernelKind kernel, double h_over_p) {
  const int reach = static_cast<int>(std::ceil(kKernelSupport * h_over_p));
  double sum = 0.0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int l = -reach; l <= reach; ++l) {
        const double r = std::sqrt(double(i * i + j * j + l * l));
        if (r > 0.0) sum -= double(l * l) * kernel_dWdr(kernel, r, h_over_p) / r;
      }
  return sum;
}

Periodicity Periodicity::of(const neighbors::Box& box) {
  Periodicity p;
  for (int a = 0; a < 2; ++a)
    if (box.periodic[a]) {
      p.lo[a] = box.lo[a];
      p.length[a] = box.length(a);
    }
  return p;
}

void FlowBlock::resize(std::size_t rows, std::size_t fluid_rows) {
  n = rows;
  n_fluid = fluid_rows;
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &ux, &uy, &uz, &rho, &p, &mass, &mu, &ax, &ay, &az, &drho, &ext_ax,
                  &ext_ay, &ext_az, &impulse_x, &impulse_y, &impulse_z, &p_over_rho2, &volume})
    v->resize(rows);
}

void build_flow_pairs(const FlowBlock& b, const neighbors::Box& box, double radius, neighbors::CellGrid& grid,
                      neighbors::PairList& out) {
  build_flow_pairs({b.x.data(), b.y.data(), b.z.data(), b.n}, b.n_fluid, box, radius, grid, out);
}

void build_flow_pairs(const neighbors::Positions& pos, std::size_t nf, const neighbors::Box& box, double radius,
                      neighbors::CellGrid& grid, neighbors::PairList& out) {
  neighbors::build_pairs(pos, radius, box, grid, out);
  // Drop wall-wall pairs in place (rows stay ascending).
  std::size_t k = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i < pos.n; ++i) {
    const std::size_t end = out.row_start[i + 1];
    const bool wall_row = i >= nf;
    for (std::size_t j = start; j < end; ++j)
      if (!wall_row || out.col[j] < nf) out.col[k++] = out.col[j];
    start = end;
    out.row_start[i + 1] = k;
  }
  out.col.resize(k);
}

namespace {

template <bool Periodic>
inline void separation(const Periodicity& per, double& dx, double& dy) {
  if constexpr (Periodic) {
    if (per.length[0] > 0.0) dx -= per.length[0] * std::round(dx / per.length[0]);
    if (per.length[1] > 0.0) dy -= per.length[1] * std::round(dy / per.length[1]);
  }
}

// The pair loops run branch-free over every entry of a row (so they vectorise): the list holds
// pairs out to support + skin, and an entry outside (0, support) contributes exactly nothing
// through in(r2) = 0 (the kernels vanish at the support already; the mask also drops coincident
// particles, whose r_ab has no direction). r is kept > 0 so that W'(r) / r stays finite where
// the mask zeroes it.
template <class Kernel>
struct PairKernel {
  double h, S2;
  double in(double r2) const { return r2 > 0.0 && r2 < S2 ? 1.0 : 0.0; }
  static double r_of(double r2) { return std::sqrt(std::max(r2, std::numeric_limits<double>::min())); }
  double W(double r2) const { return in(r2) * Kernel::W(r_of(r2), h); }
  double F(double r2) const {   // grad_a W_ab = F r_ab
    const double r = r_of(r2);
    return in(r2) * (Kernel::dWdr(r, h) / r);
  }
};
// Wendland C2: W'(r) / r = -5 (norm / h^5) (1 - q/2)^3, with no division by r or h.
template <>
struct PairKernel<WendlandC2> {
  double h, S2;
  double inv_h = 1.0 / h, f_norm = -5.0 * WendlandC2::norm * inv_h * inv_h * inv_h * inv_h * inv_h;
  double in(double r2) const { return r2 > 0.0 && r2 < S2 ? 1.0 : 0.0; }
  double W(double r2) const { return in(r2) * WendlandC2::W(std::sqrt(r2), h); }
  double F(double r2) const {
    const double a = std::max(1.0 - 0.5 * std::sqrt(r2) * inv_h, 0.0);
    return in(r2) * f_norm * (a * a * a);
  }
};

// Rows [first, last) in parallel: row(a, j0, j1) runs the pair loop of row a over the CSR
// entries [j0, j1). Rows are independent (each pair is evaluated from both ends), so the sums
// do not depend on the thread count.
template <class Row>
void for_rows(const neighbors::PairList& pl, std::size_t first, std::size_t last, Row&& row) {
  const std::size_t* rs = pl.row_start.data();
#pragma omp parallel for schedule(dynamic, 128) if (last - first >= kParallelMin / 4)
  for (std::size_t a = first; a < last; ++a) row(a, rs[a], rs[a + 1]);
}

// r_ab for the pair (a, b), minimum image on periodic axes.
template <bool Periodic>
struct Geometry {
  const double *x, *y, *z;
  const Periodicity& per;
  void operator()(std::size_t a, std::uint32_t b, double& dx, double& dy, double& dz, double& r2) const {
    dx = x[a] - x[b];
    dy = y[a] - y[b];
    dz = z[a] - z[b];
    separation<Periodic>(per, dx, dy);
    r2 = dx * dx + dy * dy + dz * dz;
  }
};

template <bool Periodic>
Geometry<Periodic> geometry_of(const FlowBlock& b, const Periodicity& per) {
  return {b.x.data(), b.y.data(), b.z.data(), per};
}

template <class Kernel, bool Periodic>
void prepare_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b) {
  const double rho0 = c.rho0_kg_per_m3, B = c.B_Pa();
  const std::size_t nf = b.n_fluid;
  for (std::size_t a = 0; a < nf; ++a) {
    b.p[a] = tait_pressure(b.rho[a], rho0, B);
    b.ux[a] = b.vx[a];
    b.uy[a] = b.vy[a];
    b.uz[a] = b.vz[a];
  }
  const PairKernel<Kernel> K{c.h_m, c.support_m() * c.support_m()};
  const auto geo = geometry_of<Periodic>(b, per);
  const double gx = c.gravity[0], gy = c.gravity[1], gz = c.gravity[2];
  const std::uint32_t* col = pl.col.data();
  const double *p = b.p.data(), *rho = b.rho.data(), *vx = b.vx.data(), *vy = b.vy.data(), *vz = b.vz.data();
  // Wall rows: every neighbour is fluid (build_flow_pairs drops wall-wall pairs).
  for_rows(pl, nf, b.n, [&](std::size_t w, std::size_t j0, std::size_t j1) {
    double sW = 0.0, sp = 0.0, sr = 0.0, svx = 0.0, svy = 0.0, svz = 0.0;
    for (std::size_t j = j0; j < j1; ++j) {
      const std::uint32_t f = col[j];
      double dx, dy, dz, r2;
      geo(w, f, dx, dy, dz, r2);
      if (!K.in(r2)) continue;
      const double W = K.W(r2);
      sW += W;
      sp += p[f] * W;
      sr += rho[f] * (gx * dx + gy * dy + gz * dz) * W;
      svx += vx[f] * W;
      svy += vy[f] * W;
      svz += vz[f] * W;
    }
    if (sW > 0.0) {
      const double pw = std::max(0.0, (sp + sr) / sW);
      b.p[w] = pw;
      b.rho[w] = tait_density(pw, rho0, B);
      b.ux[w] = 2.0 * b.vx[w] - svx / sW;
      b.uy[w] = 2.0 * b.vy[w] - svy / sW;
      b.uz[w] = 2.0 * b.vz[w] - svz / sW;
    } else {   // no fluid in reach this evaluation
      b.p[w] = 0.0;
      b.rho[w] = rho0;
      b.ux[w] = b.vx[w];
      b.uy[w] = b.vy[w];
      b.uz[w] = b.vz[w];
    }
  });
  // p / rho^2 of every row, once per evaluation instead of once per pair.
  for (std::size_t a = 0; a < b.n; ++a) b.p_over_rho2[a] = b.p[a] / (b.rho[a] * b.rho[a]);
}

template <class Kernel, bool Periodic>
void continuity_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b) {
  const std::size_t nf = b.n_fluid;
  // Fluid volumes m / rho, once per evaluation (the diffusion term's V_b).
  for (std::size_t a = 0; a < nf; ++a) b.volume[a] = b.mass[a] / b.rho[a];
  const double diff = 2.0 * c.delta * c.h_m * c.c0_m_per_s;
  const double hydro = c.rho0_kg_per_m3 / (c.c0_m_per_s * c.c0_m_per_s);
  const double gx = c.gravity[0], gy = c.gravity[1], gz = c.gravity[2], eta2 = c.eta2_m2();
  const PairKernel<Kernel> K{c.h_m, c.support_m() * c.support_m()};
  const auto geo = geometry_of<Periodic>(b, per);
  const std::uint32_t* col = pl.col.data();
  const double *mass = b.mass.data(), *rho = b.rho.data(), *vol = b.volume.data();
  const double *vx = b.vx.data(), *vy = b.vy.data(), *vz = b.vz.data();
  for_rows(pl, 0, nf, [&](std::size_t a, std::size_t j0, std::size_t j1) {
    const double vxa = vx[a], vya = vy[a], vza = vz[a], ra = rho[a];
    double sdr = 0.0;
    for (std::size_t j = j0; j < j1; ++j) {
      const std::uint32_t bb = col[j];
      double dx, dy, dz, r2;
      geo(a, bb, dx, dy, dz, r2);
      if (!K.in(r2)) continue;
      const double F = K.F(r2);
      // The neighbour's own velocity (a wall's rigid velocity).
      const double conv = mass[bb] * F * ((vxa - vx[bb]) * dx + (vya - vy[bb]) * dy + (vza - vz[bb]) * dz);
      // delta-SPH between fluid particles only (a wall's density is extrapolated, not carried).
      const bool fluid_b = bb < nf;
      const double rb = fluid_b ? rho[bb] : ra, Vb = fluid_b ? vol[bb] : 0.0;
      const double dd = (ra - rb) - hydro * (gx * dx + gy * dy + gz * dz);
      sdr += conv + diff * Vb * dd * F * r2 / (r2 + eta2);
    }
    b.drho[a] = sdr;
  });
}

template <class Kernel, bool Periodic, bool FluidRows>
void momentum_rows(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b,
                   std::size_t first, std::size_t last) {
  const std::size_t nf = b.n_fluid;
  const double eta2 = c.eta2_m2(), sG = c.gradient_scale, sL = c.laplacian_scale;
  const PairKernel<Kernel> K{c.h_m, c.support_m() * c.support_m()};
  const auto geo = geometry_of<Periodic>(b, per);
  const std::uint32_t* col = pl.col.data();
  const double *mass = b.mass.data(), *rho = b.rho.data(), *pr2 = b.p_over_rho2.data(), *mu = b.mu.data();
  const double *ux = b.ux.data(), *uy = b.uy.data(), *uz = b.uz.data();
  for_rows(pl, first, last, [&](std::size_t a, std::size_t j0, std::size_t j1) {
    const double Pa = pr2[a], ra = rho[a], mua = mu[a], uxa = ux[a], uya = uy[a], uza = uz[a];
    double sax = 0.0, say = 0.0, saz = 0.0;
    for (std::size_t j = j0; j < j1; ++j) {
      const std::uint32_t bb = col[j];
      double dx, dy, dz, r2;
      geo(a, bb, dx, dy, dz, r2);
      if (!K.in(r2)) continue;
      const double F = K.F(r2);
      const double mb = mass[bb], rb = rho[bb];
      const double pp = sG * mb * (Pa + pr2[bb]) * F;
      // Morris viscosity, twice the harmonic mean; against a wall the fluid's own mu (walls
      // carry mu = 0, and a wall row's neighbours are all fluid).
      // mu_ab = num / den, folded into the one division of the viscous term.
      double num, den;
      if constexpr (FluidRows) {
        const double mub = mu[bb], sum = mua + mub;
        const bool fluid_b = bb < nf;
        num = fluid_b ? 4.0 * (mua * mub) : 2.0 * mua;
        den = fluid_b ? std::max(sum, std::numeric_limits<double>::min()) : 1.0;
      } else {
        num = 2.0 * mu[bb];
        den = 1.0;
      }
      const double visc = sL * mb * num * F * r2 / (den * (ra * rb) * (r2 + eta2));
      sax += -pp * dx + visc * (uxa - ux[bb]);
      say += -pp * dy + visc * (uya - uy[bb]);
      saz += -pp * dz + visc * (uza - uz[bb]);
    }
    if constexpr (FluidRows) {
      b.ax[a] = sax + (c.gravity[0] + b.ext_ax[a]);
      b.ay[a] = say + (c.gravity[1] + b.ext_ay[a]);
      b.az[a] = saz + (c.gravity[2] + b.ext_az[a]);
    } else {
      b.ax[a] = sax;
      b.ay[a] = say;
      b.az[a] = saz;
    }
  });
}

template <class Kernel, bool Periodic>
void momentum_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b,
                   bool wall_forces) {
  momentum_rows<Kernel, Periodic, true>(c, per, pl, b, 0, b.n_fluid);
  if (wall_forces) momentum_rows<Kernel, Periodic, false>(c, per, pl, b, b.n_fluid, b.n);
}

template <class Kernel, bool Periodic>
void colour_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, const FlowBlock& b,
                 double* gx, double* gy, double* gz) {
  const PairKernel<Kernel> K{c.h_m, c.support_m() * c.support_m()};
  const auto geo = geometry_of<Periodic>(b, per);
  const std::uint32_t* col = pl.col.data();
  const double *mass = b.mass.data(), *rho = b.rho.data();
  for_rows(pl, 0, b.n_fluid, [&](std::size_t a, std::size_t j0, std::size_t j1) {
    double sx = 0.0, sy = 0.0, sz = 0.0;
    for (std::size_t j = j0; j < j1; ++j) {
      const std::uint32_t bb = col[j];
      double dx, dy, dz, r2;
      geo(a, bb, dx, dy, dz, r2);
      const double f = mass[bb] / rho[bb] * K.F(r2);
      sx += f * dx;
      sy += f * dy;
      sz += f * dz;
    }
    gx[a] = c.gradient_scale * sx;
    gy[a] = c.gradient_scale * sy;
    gz[a] = c.gradient_scale * sz;
  });
}

}  // namespace

namespace {
// Calls f(kernel tag, periodic tag) with the compile-time kernel and periodicity of the run.
template <class F>
void with_kernel(const FlowConstants& c, const Periodicity& per, F&& f) {
  const bool P = per.any();
  if (c.kernel == KernelKind::wendland_c2) {
    P ? f(WendlandC2{}, std::true_type{}) : f(WendlandC2{}, std::false_type{});
  } else {
    P ? f(CubicSpline{}, std::true_type{}) : f(CubicSpline{}, std::false_type{});
  }
}
}  // namespace

void prepare_evaluation(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b) {
  with_kernel(c, per, [&](auto k, auto P) { prepare_impl<decltype(k), decltype(P)::value>(c, per, pl, b); });
}

void continuity_rates(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b) {
  with_kernel(c, per, [&](auto k, auto P) { continuity_impl<decltype(k), decltype(P)::value>(c, per, pl, b); });
}

void momentum_rates(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b,
                    bool wall_forces) {
  with_kernel(c, per, [&](auto k, auto P) {
    prepare_impl<decltype(k), decltype(P)::value>(c, per, pl, b);
    momentum_impl<decltype(k), decltype(P)::value>(c, per, pl, b, wall_forces);
  });
}

void colour_gradient(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, const FlowBlock& b,
                     double* gx, double* gy, double* gz) {
  with_kernel(c, per, [&](auto k, auto P) { colour_impl<decltype(k), decltype(P)::value>(c, per, pl, b, gx, gy, gz); });
}

double FlowLimits::dt_s() const { return std::min({dt_cfl_s, dt_visc_s, dt_force_s}); }

FlowLimits flow_limits(const FlowConstants& c, const FlowBlock& b) {
  FlowLimits L;
  double v2 = 0.0, a2 = 0.0, mu = 0.0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    v2 = std::max(v2, b.vx[a] * b.vx[a] + b.vy[a] * b.vy[a] + b.vz[a] * b.vz[a]);
    a2 = std::max(a2, b.ax[a] * b.ax[a] + b.ay[a] * b.ay[a] + b.az[a] * b.az[a]);
    mu = std::max(mu, b.mu[a]);
  }
  L.v_max = std::sqrt(v2);
  L.a_max = std::sqrt(a2);
  L.mu_max = mu;
  const double h = c.h_m, inf = std::numeric_limits<double>::infinity();
  L.dt_cfl_s = c.cfl * h / (c.c0_m_per_s + L.v_max);
  L.dt_visc_s = mu > 0.0 ? 0.125 * h * h * c.rho0_kg_per_m3 / mu : inf;
  L.dt_force_s = L.a_max > 0.0 ? 0.25 * std::sqrt(h / L.a_max) : inf;
  return L;
}

void half_kick(FlowBlock& b, double dt, bool walls) {
  const double k = 0.5 * dt;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    b.vx[a] += k * b.ax[a];
    b.vy[a] += k * b.ay[a];
    b.vz[a] += k * b.az[a];
  }
  if (walls)
    for (std::size_t w = b.n_fluid; w < b.n; ++w) {
      b.impulse_x[w] += k * b.mass[w] * b.ax[w];
      b.impulse_y[w] += k * b.mass[w] * b.ay[w];
      b.impulse_z[w] += k * b.mass[w] * b.az[w];
    }
}

void advance_density(const FlowConstants& c, FlowBlock& b, double dt) {
  const double lo = c.rho_min_kg_per_m3(), hi = c.rho_max_kg_per_m3();
  std::size_t limited = 0, low = 0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    const double rho = b.rho[a] + dt * b.drho[a];
    const double held = std::clamp(rho, lo, hi);
    limited += held != rho;
    low += rho < lo;
    b.rho[a] = held;
  }
  b.density_limited += limited;
  b.density_limited_low += low;
}

double drift(FlowBlock& b, const Periodicity& per, double dt) {
  double d2 = 0.0;
  for (std::size_t a = 0; a < b.n_fluid; ++a) {
    const double dx = dt * b.vx[a], dy = dt * b.vy[a], dz = dt * b.vz[a];
    b.x[a] += dx;
    b.y[a] += dy;
    b.z[a] += dz;
    d2 = std::max(d2, dx * dx + dy * dy + dz * dz);
    if (per.length[0] > 0.0) b.x[a] -= per.length[0] * std::floor((b.x[a] - per.lo[0]) / per.length[0]);
    if (per.length[1] > 0.0) b.y[a] -= per.length[1] * std::floor((b.y[a] - per.lo[1]) / per.length[1]);
  }
  return std::sqrt(d2);
}

void pair_momentum_rate(const FlowConstants& c, const FlowBlock& b, double out[3]) {
  out[0] = out[1] = out[2] = 0.0;
  for (std::size_t a = 0; a < b.n; ++a) {
    const bool f = b.is_fluid(a);
    out[0] += b.mass[a] * (b.ax[a] - (f ? c.gravity[0] + b.ext_ax[a] : 0.0));
    out[1] += b.mass[a] * (b.ay[a] - (f ? c.gravity[1] + b.ext_ay[a] : 0.0));
    out[2] += b.mass[a] * (b.az[a] - (f ? c.gravity[2] + b.ext_az[a] : 0.0));
  }
}

}  // namespace lpbf::sph
