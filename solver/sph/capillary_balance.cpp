#include "solver/sph/capillary_balance.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "solver/base/parallel.hpp"

namespace lpbf::sph {

namespace {

inline bool on_surface(const CapillaryRows& o, std::size_t a) { return o.nx[a] != 0.0 || o.ny[a] != 0.0 || o.nz[a] != 0.0; }

template <class Kernel>
void balance_impl(const SurfaceTensionLaw& law, const FlowConstants& c, const Periodicity& per,
                  const neighbors::PairList& pl, const FlowBlock& b, const double* T, double delta_integral,
                  CapillaryRows& o, std::vector<double>& kappa) {
  const std::size_t nf = b.n_fluid;
  const double h = c.h_m, S2 = c.support_m() * c.support_m(), sG = c.gradient_scale;
  const std::size_t* rs = pl.row_start.data();
  const std::uint32_t* col = pl.col.data();
  // The curvature of the capillary pressure (the free surface's, kappa_surface_per_m): a surface
  // row's own, a row within the support of the surface the kernel-weighted mean of its surface
  // neighbours', 0 elsewhere.
#pragma omp parallel for schedule(dynamic, 128) if (nf >= kParallelMin / 4)
  for (std::size_t a = 0; a < nf; ++a) {
    if (on_surface(o, a)) {
      kappa[a] = o.kappa_surface_per_m[a];
      continue;
    }
    double sw = 0.0, sk = 0.0;
    for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
      const std::uint32_t q = col[j];
      if (q >= nf || !on_surface(o, q)) continue;
      const double r2 = pair_offset(per, b.x.data(), b.y.data(), b.z.data(), a, q).r2;
      if (r2 >= S2) continue;
      const double W = Kernel::W(std::sqrt(r2), h);
      sw += W;
      sk += W * o.kappa_surface_per_m[q];
    }
    kappa[a] = sw > 0.0 ? sk / sw : 0.0;
  }
#pragma omp parallel for schedule(dynamic, 128) if (nf >= kParallelMin / 4)
  for (std::size_t a = 0; a < nf; ++a) {
    // The Marangoni part of capillary_forces' force: its total minus its normal (CSF) part.
    double mx = 0.0, my = 0.0, mz = 0.0;
    if (on_surface(o, a)) {
      const double g = std::sqrt(o.gx[a] * o.gx[a] + o.gy[a] * o.gy[a] + o.gz[a] * o.gz[a]);
      const double csf = b.mass[a] / b.rho[a] * g / delta_integral * law.sigma_N_per_m(T[a]) * o.kappa_per_m[a];
      mx = o.fx_N[a] - csf * o.nx[a];
      my = o.fy_N[a] - csf * o.ny[a];
      mz = o.fz_N[a] - csf * o.nz[a];
    }
    double fx = 0.0, fy = 0.0, fz = 0.0;
    if (kappa[a] != 0.0) {
      const double ia2 = 1.0 / (b.rho[a] * b.rho[a]);
      for (std::size_t j = rs[a]; j < rs[a + 1]; ++j) {
        const std::uint32_t q = col[j];
        const auto [dx, dy, dz, r2] = pair_offset(per, b.x.data(), b.y.data(), b.z.data(), a, q);
        if (r2 >= S2 || r2 <= 0.0) continue;
        const double r = std::sqrt(r2);
        const double w = b.mass[q] * (ia2 + 1.0 / (b.rho[q] * b.rho[q])) * Kernel::dWdr(r, h) / r;
        fx += w * dx;
        fy += w * dy;
        fz += w * dz;
      }
      const double p_sigma = law.sigma_N_per_m(T[a]) * kappa[a];
      const double k = p_sigma * b.mass[a] * sG;
      fx *= k, fy *= k, fz *= k;
    }
    o.fx_N[a] = fx + mx;
    o.fy_N[a] = fy + my;
    o.fz_N[a] = fz + mz;
  }
}

}  // namespace

void balance_capillary_forces(const SurfaceTensionLaw& law, const FlowConstants& c, const Periodicity& per,
                              const neighbors::PairList& pairs, const FlowBlock& b, const double* T_K_row,
                              double delta_integral, CapillaryRows& out, std::vector<double>& kappa) {
  kappa.resize(b.n_fluid);
  if (b.n_fluid == 0) return;
  if (c.kernel == KernelKind::wendland_c2)
    return balance_impl<WendlandC2>(law, c, per, pairs, b, T_K_row, delta_integral, out, kappa);
  balance_impl<CubicSpline>(law, c, per, pairs, b, T_K_row, delta_integral, out, kappa);
}

core::ParameterGroup interface_stabilisation_keys() {
  using K = core::KeyType;
  return {"surface_tension.reference_K",
          {
              {"surface_tension.balanced_force", K::Boolean, false, {}, {}, false, {}, 0, "interface stabilisation: the capillary pressure sigma kappa through the SPH pressure operator on the surface rows and the layers below them (balanced force, Francois et al. 2006); false: CSF on the top layer only"},
              {"surface_tension.particle_shifting", K::Boolean, false, {}, {}, false, {}, 0, "interface stabilisation: particle shifting of the melt at every flow sub-step, tangential on and near the free surface (Sun et al. 2017, Lind et al. 2012)"},
          }};
}

}  // namespace lpbf::sph
