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
                  &ext_ay, &ext_az, &impulse_x, &impulse_y, &impulse_z})
    v->resize(rows);
}

void build_flow_pairs(const FlowBlock& b, const neighbors::Box& box, double radius, neighbors::CellGrid& grid,
                      neighbors::PairList& out) {
  neighbors::build_pairs({b.x.data(), b.y.data(), b.z.data(), b.n}, radius, box, grid, out);
  // Drop wall-wall pairs in place (rows stay ascending).
  std::size_t k = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i < b.n; ++i) {
    const std::size_t end = out.row_start[i + 1];
    const bool wall_row = !b.is_fluid(i);
    for (std::size_t j = start; j < end; ++j)
      if (!wall_row || b.is_fluid(out.col[j])) out.col[k++] = out.col[j];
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

// Rows [first, last) of the pair list in parallel: make_row(a) returns an accumulator whose
// add(b, dx, dy, dz, r2) sees every neighbour b within the support (r_ab = (dx, dy, dz) > 0,
// minimum image) and whose store() ends the row.
template <bool Periodic, class MakeRow>
void sweep(const Periodicity& per, const neighbors::PairList& pl, const FlowBlock& b, double support_m,
           std::size_t first, std::size_t last, MakeRow&& make_row) {
  const double S2 = support_m * support_m;
  const double* x = b.x.data();
  const double* y = b.y.data();
  const double* z = b.z.data();
  const std::size_t* rs = pl.row_start.data();
  const std::uint32_t* col = pl.col.data();
#pragma omp parallel for schedule(dynamic, 128) if (last - first >= kParallelMin / 4)
  for (std::size_t a = first; a < last; ++a) {
    auto row = make_row(a);
    const double xa = x[a], ya = y[a], za = z[a];
    for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
      const std::uint32_t bb = col[j];
      double dx = xa - x[bb], dy = ya - y[bb];
      const double dz = za - z[bb];
      separation<Periodic>(per, dx, dy);
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= S2 || r2 <= 0.0) continue;
      row.add(bb, dx, dy, dz, r2);
    }
    row.store();
  }
}

template <class Kernel, bool Periodic>
void prepare_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b) {
  const double rho0 = c.rho0_kg_per_m3, B = c.B_Pa(), h = c.h_m;
  const std::size_t nf = b.n_fluid;
  for (std::size_t a = 0; a < nf; ++a) {
    b.p[a] = tait_pressure(b.rho[a], rho0, B);
    b.ux[a] = b.vx[a];
    b.uy[a] = b.vy[a];
    b.uz[a] = b.vz[a];
  }
  struct Row {
    FlowBlock& b;
    const FlowConstants& c;
    std::size_t w;
    double h, rho0, B;
    double sW = 0.0, sp = 0.0, sr = 0.0, svx = 0.0, svy = 0.0, svz = 0.0;
    void add(std::uint32_t f, double dx, double dy, double dz, double r2) {
      const double W = Kernel::W(std::sqrt(r2), h);
      sW += W;
      sp += b.p[f] * W;
      sr += b.rho[f] * (c.gravity[0] * dx + c.gravity[1] * dy + c.gravity[2] * dz) * W;
      svx += b.vx[f] * W;
      svy += b.vy[f] * W;
      svz += b.vz[f] * W;
    }
    void store() {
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
    }
  };
  sweep<Periodic>(per, pl, b, c.support_m(), nf, b.n, [&](std::size_t w) { return Row{b, c, w, h, rho0, B}; });
}

template <class Kernel, bool Periodic>
void continuity_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b) {
  struct Row {
    FlowBlock& b;
    std::size_t a;
    double h, eta2, diff, hydro;
    const double* g;
    double sdr = 0.0;
    void add(std::uint32_t bb, double dx, double dy, double dz, double r2) {
      const double F = Kernel::dWdr(std::sqrt(r2), h) / std::sqrt(r2);   // grad_a W_ab = F r_ab
      const double mb = b.mass[bb];
      // The neighbour's own velocity (a wall's rigid velocity).
      sdr += mb * F * ((b.vx[a] - b.vx[bb]) * dx + (b.vy[a] - b.vy[bb]) * dy + (b.vz[a] - b.vz[bb]) * dz);
      if (b.is_fluid(bb)) {
        const double rb = b.rho[bb];
        const double dd = (b.rho[a] - rb) - hydro * (g[0] * dx + g[1] * dy + g[2] * dz);
        sdr += diff * (mb / rb) * dd * F * r2 / (r2 + eta2);
      }
    }
    void store() { b.drho[a] = sdr; }
  };
  const double diff = 2.0 * c.delta * c.h_m * c.c0_m_per_s;
  const double hydro = c.rho0_kg_per_m3 / (c.c0_m_per_s * c.c0_m_per_s);
  sweep<Periodic>(per, pl, b, c.support_m(), 0, b.n_fluid,
                  [&](std::size_t a) { return Row{b, a, c.h_m, c.eta2_m2(), diff, hydro, c.gravity}; });
}

template <class Kernel, bool Periodic>
void momentum_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, FlowBlock& b,
                   bool wall_forces) {
  struct Row {
    FlowBlock& b;
    const FlowConstants& c;
    std::size_t a;
    bool fluid_a;
    double Pa, sax = 0.0, say = 0.0, saz = 0.0;
    void add(std::uint32_t bb, double dx, double dy, double dz, double r2) {
      const double F = Kernel::dWdr(std::sqrt(r2), c.h_m) / std::sqrt(r2);
      const double mb = b.mass[bb], rb = b.rho[bb], ra = b.rho[a];
      const double pp = c.gradient_scale * mb * (Pa + b.p[bb] / (rb * rb)) * F;
      // Morris viscosity, twice the harmonic mean; against a wall the fluid's own mu.
      const double mua = b.mu[a], mub = b.mu[bb];
      double mu_ab;
      if (fluid_a && b.is_fluid(bb)) mu_ab = mua + mub > 0.0 ? 4.0 * (mua * mub) / (mua + mub) : 0.0;
      else mu_ab = 2.0 * (fluid_a ? mua : mub);
      const double visc = c.laplacian_scale * mb * mu_ab * F * r2 / ((ra * rb) * (r2 + c.eta2_m2()));
      sax += -pp * dx + visc * (b.ux[a] - b.ux[bb]);
      say += -pp * dy + visc * (b.uy[a] - b.uy[bb]);
      saz += -pp * dz + visc * (b.uz[a] - b.uz[bb]);
    }
    void store() {
      const double* g = c.gravity;
      b.ax[a] = sax + (fluid_a ? g[0] + b.ext_ax[a] : 0.0);
      b.ay[a] = say + (fluid_a ? g[1] + b.ext_ay[a] : 0.0);
      b.az[a] = saz + (fluid_a ? g[2] + b.ext_az[a] : 0.0);
    }
  };
  sweep<Periodic>(per, pl, b, c.support_m(), 0, wall_forces ? b.n : b.n_fluid, [&](std::size_t a) {
    return Row{b, c, a, b.is_fluid(a), b.p[a] / (b.rho[a] * b.rho[a])};
  });
}

template <class Kernel, bool Periodic>
void colour_impl(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pl, const FlowBlock& b,
                 double* gx, double* gy, double* gz) {
  struct Row {
    const FlowBlock& b;
    std::size_t a;
    double h;
    double* out[3];
    double s[3] = {0.0, 0.0, 0.0};
    void add(std::uint32_t bb, double dx, double dy, double dz, double r2) {
      const double f = b.mass[bb] / b.rho[bb] * Kernel::dWdr(std::sqrt(r2), h) / std::sqrt(r2);
      s[0] += f * dx;
      s[1] += f * dy;
      s[2] += f * dz;
    }
    double scale;
    void store() {
      for (int k = 0; k < 3; ++k) out[k][a] = scale * s[k];
    }
  };
  sweep<Periodic>(per, pl, b, c.support_m(), 0, b.n_fluid,
                  [&](std::size_t a) { return Row{b, a, c.h_m, {gx, gy, gz}, {0.0, 0.0, 0.0}, c.gradient_scale}; });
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
