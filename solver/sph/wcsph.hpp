#pragma once
// Weakly compressible SPH for the melt (physics.md 3): the operators of one flow sub-step on a
// compact block (fluid rows [0, n_fluid), then the solid wall rows within reach): continuity
// with delta-SPH, Tait EOS, Morris viscosity, Adami walls, kick-drift-kick. Wall rows receive
// the exact opposite of every fluid pair force, so momentum is conserved to round-off.
// Equations, corrections and the sub-step bound: docs/solver-internals.md.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "solver/neighbors/cell_list.hpp"
#include "solver/core/kernels.hpp"

namespace lpbf::sph {

struct FlowConstants {
  KernelKind kernel = KernelKind::wendland_c2;
  double h_m = 0.0;
  double rho0_kg_per_m3 = 0.0;     // Tait reference density (the particles' rest density)
  double c0_m_per_s = 30.0;        // artificial sound speed
  double delta = 0.1;              // density diffusion
  double gravity[3] = {0.0, 0.0, -9.81};
  double laplacian_scale = 1.0;    // s_L
  double gradient_scale = 1.0;     // s_G
  double cfl = 0.25;
  // Density limiter: rho stays within rho_0 (1 +- density_band). At |v| <= c_0/10 the melt's
  // density departs from rho_0 by ~1 %; a particle far outside the band is a numerical event (a
  // droplet squeezed between a grain the melt drives and the plate, a lone particle), and the
  // Tait pressure of (rho/rho_0)^7 at 2.7 rho_0 is 10^3 B: accelerations of 10^11 m/s^2 that
  // took the flow sub-step below 1 ns. DualSPHysics bounds rho the same way (RhopOut, 700-1300
  // kg/m^3 for water: +-30 %); here the particle stays and its density is held at the band's edge.
  double density_band = 0.3;

  double B_Pa() const { return rho0_kg_per_m3 * c0_m_per_s * c0_m_per_s / 7.0; }
  double rho_min_kg_per_m3() const { return rho0_kg_per_m3 * (1.0 - density_band); }   // the band's edges
  double rho_max_kg_per_m3() const { return rho0_kg_per_m3 * (1.0 + density_band); }
  double support_m() const { return kKernelSupport * h_m; }
  double eta2_m2() const { return 0.01 * h_m * h_m; }
};

// -sum_b V_b z_ab^2 W'(r_ab) / r_ab over a simple cubic lattice of spacing p (1 for an exact gradient).
double lattice_gradient_moment(KernelKind kernel, double h_over_p);

inline double tait_pressure(double rho, double rho0, double B) {
  const double x = rho / rho0, x2 = x * x, x3 = x2 * x;
  return B * (x3 * x3 * x - 1.0);
}
double tait_density(double p, double rho0, double B);   // inverse of tait_pressure

// Lateral periodicity of the box (x, y): lengths > 0 wrap with the minimum image.
struct Periodicity {
  double lo[2] = {0.0, 0.0};
  double length[2] = {0.0, 0.0};   // 0: not periodic
  static Periodicity of(const neighbors::Box& box);
  bool any() const { return length[0] > 0.0 || length[1] > 0.0; }
};

// r_a - r_q by the minimum image across the periodic sides, and its square.
struct PairOffset {
  double dx, dy, dz, r2;
};
inline PairOffset pair_offset(const Periodicity& per, const double* x, const double* y, const double* z, std::size_t a,
                              std::uint32_t q) {
  double dx = x[a] - x[q], dy = y[a] - y[q];
  const double dz = z[a] - z[q];
  if (per.length[0] > 0.0) dx -= per.length[0] * std::round(dx / per.length[0]);
  if (per.length[1] > 0.0) dy -= per.length[1] * std::round(dy / per.length[1]);
  return {dx, dy, dz, dx * dx + dy * dy + dz * dz};
}

struct FlowBlock {
  std::size_t n = 0, n_fluid = 0;
  std::vector<double> x, y, z;         // [m]
  std::vector<double> vx, vy, vz;      // [m/s]; walls: the wall's own (rigid) velocity
  std::vector<double> ux, uy, uz;      // velocity seen by the viscous term: fluid v, walls v~
  std::vector<double> rho, p, mass, mu;   // mu [Pa s]: fluid rows (walls 0)
  std::vector<double> ax, ay, az, drho;   // fluid: dv/dt and drho/dt; walls: SPH force / m
  std::vector<double> ext_ax, ext_ay, ext_az;   // fluid: external force / m
  std::vector<double> impulse_x, impulse_y, impulse_z;   // walls: accumulated SPH impulse [N s]
  // Per-evaluation scratch of the pair loops: p / rho^2 [m^5 / (kg s^2)] (every row) and m / rho
  // [m^3] (fluid rows), so that no pair divides by a neighbour's density.
  std::vector<double> p_over_rho2, volume;
  std::size_t density_limited = 0;     // fluid-row updates the density limiter held (cumulative)
  std::size_t density_limited_low = 0; // ... of them at the band's lower edge (expanded, not compressed)

  void resize(std::size_t rows, std::size_t fluid_rows);
  bool is_fluid(std::size_t row) const { return row < n_fluid; }
};

// Pairs within `radius` over the block's positions (CSR): fluid rows list every neighbour, wall
// rows only their fluid neighbours (walls do not interact with walls).
void build_flow_pairs(const FlowBlock& b, const neighbors::Box& box, double radius, neighbors::CellGrid& scratch,
                      neighbors::PairList& out);
// The same over rows at `pos`, rows [0, n_fluid) fluid.
void build_flow_pairs(const neighbors::Positions& pos, std::size_t n_fluid, const neighbors::Box& box, double radius,
                      neighbors::CellGrid& scratch, neighbors::PairList& out);

// Pressures (fluid: EOS; walls: extrapolated) and the viscous velocities u.
void prepare_evaluation(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pairs, FlowBlock& b);
// drho/dt of every fluid row (continuity + density diffusion) at the current x, v, rho.
void continuity_rates(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pairs, FlowBlock& b);
// dv/dt of every fluid row (and, if `wall_forces`, the SPH force / m of every wall row) at the
// current x, rho, v; calls prepare_evaluation first.
void momentum_rates(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pairs, FlowBlock& b,
                    bool wall_forces);

// Colour-function gradient of every fluid row, grad c_a = s_G sum_b V_b grad_a W_ab over all its
// neighbours (fluid and walls: both are metal), V_b = m_b / rho_b (physics.md 6, option 3). It
// vanishes inside the metal and points into it at a free surface (recoil.hpp turns it into the
// particle's share of the surface). Output arrays: n_fluid rows.
void colour_gradient(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pairs,
                     const FlowBlock& b, double* gx, double* gy, double* gz);

struct FlowLimits {
  double v_max = 0.0, a_max = 0.0, mu_max = 0.0;
  double dt_cfl_s = 0.0, dt_visc_s = 0.0, dt_force_s = 0.0;
  double dt_s() const;
};
FlowLimits flow_limits(const FlowConstants& c, const FlowBlock& b);

// One sub-step of dt, as melt_flow and the tests take it (rates of the entry state must be
// current; `after_drift` may rebuild the pairs before the new rates are evaluated):
//   half_kick(dt); drift(dt); after_drift(); continuity_rates; advance_density(dt);
//   momentum_rates; half_kick(dt).
// Density is advanced like a position, with the half-step velocity (a leapfrog for the acoustic
// pair rho <-> v), never with a lagged rate: kicking rho alongside v makes the pressure lag the
// compression by half a step, which pumps energy into the acoustic modes.
// Half kick of the fluid velocities; with `walls`, the walls' impulse += dt/2 m a as well.
void half_kick(FlowBlock& b, double dt_s, bool walls);
void advance_density(const FlowConstants& c, FlowBlock& b, double dt_s);   // within the density band
// Drift of the fluid rows (r += dt v), wrapping periodic axes; returns the largest displacement.
double drift(FlowBlock& b, const Periodicity& per, double dt_s);

template <class AfterDrift>
void flow_sub_step(const FlowConstants& c, const Periodicity& per, const neighbors::PairList& pairs, FlowBlock& b,
                   double dt_s, bool wall_forces, double& displacement_m, AfterDrift&& after_drift) {
  half_kick(b, dt_s, wall_forces);
  displacement_m += drift(b, per, dt_s);
  after_drift();
  continuity_rates(c, per, pairs, b);
  advance_density(c, b, dt_s);
  momentum_rates(c, per, pairs, b, wall_forces);
  half_kick(b, dt_s, wall_forces);
}

// Sum of m dv/dt over all rows minus the body forces (gravity, external): zero for a
// conservative pair scheme (diagnostics and tests).
void pair_momentum_rate(const FlowConstants& c, const FlowBlock& b, double out_N[3]);

}  // namespace lpbf::sph
