#pragma once
// The `surface_tension` module: the continuum surface force (Brackbill, Kothe & Zemach 1992) and
// the Marangoni shear on the liquid free surface of the melt, evaluated at every flow sub-step
// through melt_flow's FlowForces hook (flow_region.hpp). Needs melt_flow. Equations, keys and
// their verification: docs/melt-flow.md "Surface tension and Marangoni flow".
//
//   sigma(T) = sigma_0 + dsigma/dT (T - T_ref)                  (Schneider et al. 2002)
//   n_a = grad c_a / |grad c_a|   (colour gradient of the metal, inward), on rows with
//         |grad c| h > 0.1 and a Shepard sum sum_b V_b W_ab < 0.93 (the free surface)
//   kappa_a = -div_s n  (the surface gradient of n over the surface neighbours with the
//              tangent plane's kernel-gradient correction, each principal curvature taken back
//              to the row's level; |kappa| <= 2 / h)
//   F_a = V_a delta_a [sigma_a kappa_a n_a + dsigma/dT (I - n_a n_a) grad T_a],
//   delta_a = |grad c_a| / I_flat
// I_flat is the integral of |grad c| over the particle layers of a flat free surface of the
// solver's lattice: a single-phase model has no gas side, so the liquid side's layers carry the
// whole jump of c only after this normalisation (without it the Laplace jump is about half).
//
// Wetting (surface_tension.contact_angle_deg set): where the free surface meets a wall (plate or
// grains), the normal of the surface rows within p + h of it is turned to the static contact
// angle theta (Brackbill et al. 1992 wall adhesion; in SPH Breinlinger, Polfer, Hashibon & Kraft
// 2013, with the blending and the extrapolated liquid normal of Meier et al. 2021):
//   n_a = unit(f_a n~_a + (1 - f_a)(-n_w cos theta + t_w sin theta)),
// n_w the unit wall normal out of the solid (solid-only colour gradient), n~_a the liquid-only
// colour normal blended with that of the surface rows beyond the wall's reach, t_w its unit wall-tangential
// part, f_a = clamp((d_w - p) / h, 0, 1) with d_w the distance to the nearest wall row along n_w.
// Unset: the colour counts the solid as metal (the melt's own solid wets completely).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "solver/core/module.hpp"
#include "solver/sph/flow_region.hpp"
#include "solver/sph/particle_shifting.hpp"
#include "solver/sph/wcsph.hpp"

namespace lpbf::sph {

struct SurfaceTensionLaw {
  double sigma0_N_per_m = 1.389;            // Schneider et al. 2002 at T_ref
  double dsigma_dT_N_per_m_K = -9.017e-4;
  double reference_K = 1933.15;             // 1660 C
  std::optional<double> contact_angle_deg;  // static contact angle on walls; unset: neutral (see above)
  double sigma_N_per_m(double T_K) const { return sigma0_N_per_m + dsigma_dT_N_per_m_K * (T_K - reference_K); }
  static SurfaceTensionLaw from_scene(const nlohmann::json& resolved_scene);
};

// Morris 2000: a particle's normal is used (for curvature and force) when |grad c| h exceeds this.
// On the lattice that is the top layer of a flat surface (|grad c| h = 0.61; the second layer's
// 0.036 is a difference of nearly cancelling terms, and with it the R = 10 p droplet blew up).
inline constexpr double kReliableNormal = 0.1;
// The curvature's tangential gradient correction (surface_tension.cpp, level_curvature) is used
// in full where the smaller eigenvalue of the surface neighbours' tangential second moment is at
// least kTangentIsotropyHigh of the larger, not at all below kTangentIsotropyLow (the isotropic
// form there), blended in between. Every row of the packed droplets and columns of the tests is
// above 0.5; on a melt pool's surface (the hot track with a 60 deg contact angle) 31 % of the
// evaluations are, 12 % below 0.1.
inline constexpr double kTangentIsotropyLow = 0.1;
inline constexpr double kTangentIsotropyHigh = 0.3;
// ... and when its Shepard sum sum_b V_b W_ab is below this (1 inside, 0.79 on a flat surface's
// top layer, 0.996 on the layer below it).
inline constexpr double kSurfaceShepard = 0.93;
// Capillary sub-step dt <= C sqrt(rho h^3 / (2 pi sigma)) (Brackbill et al. 1992, Morris 2000: C = 0.25).
inline constexpr double kCapillaryCourant = 0.25;

// Sum over the layers z <= 0 of a flat free surface of a simple cubic lattice (h/p given) whose
// |grad c| h passes kReliableNormal of p |grad c|, with the solver's gradient scale s_G: the
// liquid side's share of the jump of c carried by the rows the force acts on (0.472 of the 1/2
// that all layers carry, Wendland C2 at h = 1.3 p).
double flat_surface_delta_integral(KernelKind kernel, double h_over_p, double gradient_scale);

double capillary_dt_s(const FlowConstants& c, double sigma_N_per_m);

// Per fluid row of one evaluation.
struct CapillaryRows {
  std::vector<double> gx, gy, gz;        // colour gradient [1/m]
  std::vector<double> shepard;           // sum_b V_b W_ab, self included
  std::vector<double> nx, ny, nz;        // unit inward normal, 0 where not reliable
  std::vector<double> kappa_per_m;       // curvature at the row's level (the CSF's), 0 where not reliable
  std::vector<double> kappa_surface_per_m;   // at the free surface p/2 further out (the balanced force's pressure)
  std::vector<double> fx_N, fy_N, fz_N;  // CSF + Marangoni force
  std::vector<std::uint8_t> capped;      // curvature held at 2 / h
  // With a contact angle only (empty otherwise):
  std::vector<double> wx, wy, wz;        // solid-only colour gradient [1/m], then the unit wall normal (out of the solid)
  std::vector<double> lx, ly, lz;        // liquid-only colour gradient [1/m]
  std::vector<double> wall_blend;        // f_a: 0 on the wall's first layer, 1 from p + h on and without walls
  std::vector<std::uint8_t> surface;     // the row passed the free-surface tests
};
struct CapillaryTotals {
  double force_N[3] = {0.0, 0.0, 0.0};
  double force_abs_N = 0.0;   // sum of |F_a|
  double sigma_max_N_per_m = 0.0, kappa_max_per_m = 0.0, marangoni_max_N = 0.0;
  std::size_t surface = 0, capped = 0;
  std::size_t contact = 0;    // surface rows whose normal the contact angle turned (f_a < 1)
};

// Forces on the fluid rows of `b` from temperatures T_K_row (all rows, walls included: the
// temperature gradient sees the solid too); delta_integral = flat_surface_delta_integral(..).
CapillaryTotals capillary_forces(const SurfaceTensionLaw& law, const FlowConstants& c, const Periodicity& per,
                                 const neighbors::PairList& pairs, const FlowBlock& b, const double* T_K_row,
                                 double delta_integral, CapillaryRows& out);

class SurfaceTensionModule final : public core::Module, public FlowForces {
 public:
  explicit SurfaceTensionModule(core::SimulationState& s);
  void add_accelerations(const core::SimulationState& s, FlowRegion& region) override;
  double sub_step_bound_s() const override { return dt_bound_s_; }
  void count_sub_step(bool limited) override;
  nlohmann::json report() const override;
  const SurfaceTensionLaw& law() const { return law_; }

 private:
  SurfaceTensionLaw law_;
  double delta_integral_ = 1.0;
  CapillaryRows rows_;
  std::vector<double> T_row_;
  double dt_bound_s_;
  double sigma_max_seen_ = 0.0, kappa_max_seen_ = 0.0, marangoni_max_N_ = 0.0, dt_min_s_ = 0.0;
  std::size_t evaluations_ = 0, sub_steps_ = 0, limited_sub_steps_ = 0, max_surface_ = 0, capped_ = 0, max_contact_ = 0;
  // Interface stabilisation (capillary_balance.hpp, particle_shifting.hpp), as the scene enables it.
  bool balanced_ = false;
  std::vector<double> kappa_balanced_;
  std::unique_ptr<ParticleShifting> shifting_;
};

std::unique_ptr<core::Module> make_surface_tension(core::SimulationState& s);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec surface_tension_module();

}  // namespace lpbf::sph
