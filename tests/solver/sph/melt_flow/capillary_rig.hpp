#pragma once
// A FlowRig whose fluid feels the capillary force (surface_tension.hpp) at every evaluation, as
// melt_flow applies it, and the packed liquid shapes the capillary tests start from.
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "solver/sph/capillary_balance.hpp"
#include "solver/sph/particle_shifting.hpp"
#include "solver/sph/surface_tension.hpp"
#include "tests/solver/sph/melt_flow/flow_rig.hpp"

namespace lpbf::test {

struct CapillaryRig {
  FlowRig rig;
  sph::SurfaceTensionLaw law;
  std::vector<double> T;                       // per row [K]
  std::function<double(double, double, double)> T_of;   // imposed field (nullptr: uniform reference)
  sph::CapillaryRows rows;
  sph::CapillaryTotals last;
  double delta_integral;
  // The interface stabilisation, as surface_tension.balanced_force / particle_shifting switch it on
  // (off unless a test calls stabilise(): the rig starts as the CSF alone).
  bool balanced = false;
  std::vector<double> kappa_balanced;
  sph::ParticleShifting* shifting = nullptr;
  sph::ParticleShifting own_shifting;

  CapillaryRig(double p, double rho0, double c0, double sigma, double dsigma_dT)
      : rig(p, rho0, c0),
        delta_integral(sph::flat_surface_delta_integral(rig.c.kernel, rig.c.h_m / p, rig.c.gradient_scale)) {
    law.sigma0_N_per_m = sigma;
    law.dsigma_dT_N_per_m_K = dsigma_dT;
    law.reference_K = 1000.0;
    for (auto& g : rig.c.gravity) g = 0.0;
  }
  // Both keys on, as a scene with surface_tension.balanced_force = particle_shifting = true runs.
  void stabilise() {
    balanced = true;
    shifting = &own_shifting;
  }
  void forces() {
    auto& b = rig.b;
    T.resize(b.n);
    for (std::size_t r = 0; r < b.n; ++r) T[r] = T_of ? T_of(b.x[r], b.y[r], b.z[r]) : law.reference_K;
    last = sph::capillary_forces(law, rig.c, rig.per, rig.pairs, b, T.data(), delta_integral, rows);
    if (balanced)
      sph::balance_capillary_forces(law, rig.c, rig.per, rig.pairs, b, T.data(), delta_integral, rows, kappa_balanced);
    for (std::size_t a = 0; a < b.n_fluid; ++a) {
      b.ext_ax[a] = rows.fx_N[a] / b.mass[a];
      b.ext_ay[a] = rows.fy_N[a] / b.mass[a];
      b.ext_az[a] = rows.fz_N[a] / b.mass[a];
    }
  }
  void evaluate() {
    forces();
    rig.evaluate();
  }
  double dt() const { return std::min(rig.stable_dt(), sph::capillary_dt_s(rig.c, last.sigma_max_N_per_m)); }
  void step(double dt) {
    sph::flow_sub_step(rig.c, rig.per, rig.pairs, rig.b, dt, false, rig.moved_m, [&] {
      if (shifting) rig.moved_m += shifting->shift(rig.c, rig.per, rig.pairs, rig.b, dt);
      if (2.0 * rig.moved_m > rig.skin_m) rig.rebuild();
      forces();
    });
  }
};

// A sphere of R_cells p packed in concentric shells of thickness p, shell k at radius (k + 1/2) p
// holding round(4/3 pi ((k+1)^3 - k^3)) particles on a Fibonacci spiral (each shell turned
// against the last so that no two shells' spirals line up): one particle per p^3, and an outer
// layer that lies on a sphere. A lattice sphere's outer layer is a staircase, whose smoothed
// surface is curved more than the sphere (its kernel-weighted mean curvature is 1.18 x 2/R at
// R = 10 p, and the force on a half droplet 1.15 x 2 pi R sigma): that start state is not the
// sphere that Laplace's law is about.
inline void add_packed_sphere(FlowRig& rig, int R_cells) {
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < R_cells; ++k) {
    const double r = (k + 0.5) * rig.p_m;
    const int N = int(std::lround(4.0 * std::numbers::pi / 3.0 * (std::pow(k + 1, 3) - std::pow(k, 3))));
    const double c = std::cos(1.3 * k), s = std::sin(1.3 * k);
    for (int i = 0; i < N; ++i) {
      const double zs = 1.0 - (2.0 * i + 1.0) / N, rs = std::sqrt(1.0 - zs * zs), phi = golden * i + 0.7 * k;
      const double xs = rs * std::cos(phi), ys = rs * std::sin(phi);
      rig.fluid.push_back({r * xs, r * (c * ys - s * zs), r * (s * ys + c * zs)});
    }
  }
}

// A cylinder of radius R_cells p along x over [0, n_x p), axis at y = z = 0, packed the same way
// in two dimensions: slices of thickness p at x = (i + 1/2) p, each a disc of rings of width p,
// ring k at radius (k + 1/2) p holding round(pi (2k + 1)) evenly spaced particles (the annulus'
// area over p^2), each ring and each slice turned against the last. One particle per p^3, an
// outer layer on the cylinder, and the same rings in every slice: sum of r^2 over a slice is the
// same in all of them, so the packing itself carries no axial mode.
inline void add_packed_cylinder(FlowRig& rig, int R_cells, int n_x) {
  for (int i = 0; i < n_x; ++i)
    for (int k = 0; k < R_cells; ++k) {
      const double r = (k + 0.5) * rig.p_m;
      const int N = int(std::lround(std::numbers::pi * (2 * k + 1)));
      const double turn = 0.7 * k + 1.3 * i;
      for (int j = 0; j < N; ++j) {
        const double phi = turn + 2.0 * std::numbers::pi * j / N;
        rig.fluid.push_back({(i + 0.5) * rig.p_m, r * std::cos(phi), r * std::sin(phi)});
      }
    }
}

}  // namespace lpbf::test
