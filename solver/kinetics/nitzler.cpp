// The closed-form rate model of Nitzler et al. 2021 with the constants of Proell et al. 2024
// (physics.md 1.9): beta, stable alpha_s and martensite alpha_m.
//
// Each diffusional rate has the form du/dt = k u^((c-1)/c) (C - u)^((c+1)/c), exponents
// summing to 2, which integrates exactly at constant T: with w = u / (C - u),
// w(t)^(1/c) = w(0)^(1/c) + C k t / c. So beta -> alpha_s (u = X_as + eps, C = X_a,eq - X_am
// + eps), alpha_s -> beta (u = 0.9 - X_a, C = 0.9 - X_a,eq) and alpha_m -> alpha_s (u = X_as,
// C = X_as + X_am) are each advanced exactly; an isothermal hold with one active process is
// exact for any step. Where u = 0 the right-hand side is not Lipschitz and we take the
// maximal solution (a process can start without a seed; the explicit-Euler reference needs
// one). alpha_m -> alpha_s interacts with the other two, so while martensite is present the
// sub-step is split until k_as h <= kCouplingTol.
//
// alpha_s is reported as alpha_gb + alpha_wid by this rule: alpha_s formed from beta at
// T >= Params::nz_gb_above_K (where the fitted alpha_gb 1 % TTT curve lies left of
// alpha_wid's, about 1200 K: grain-boundary alpha nucleates first) is alpha_gb, below it
// alpha_wid; alpha_s from martensite decomposition is alpha_wid (as in the Murgau model);
// dissolution and the caps remove alpha_wid first, then alpha_gb (Murgau's order on heating).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "solver/kinetics/batch.hpp"
#include "solver/kinetics/equilibrium.hpp"
#include "solver/kinetics/models.hpp"

namespace lpbf::kinetics {

namespace {

constexpr double kCouplingTol = 0.01;
constexpr int kMaxCouplingSplit = 10000;

// Increase of u over h for du/dt = k u^((c-1)/c) (C - u)^((c+1)/c), 0 <= u < C (exact).
inline double closed_form_increment(double u, double C, double kh, double c) {
  const double w = u / (C - u);
  const double delta = C * kh / c;
  double dw;
  if (w > 0) {
    // w ((1 + v)^c - 1), v = delta / w^(1/c); binomial series for the small v of SPH steps
    const double v = delta / std::exp(std::log(w) / c);
    dw = v < 1e-3 ? w * c * v * (1.0 + 0.5 * (c - 1.0) * v * (1.0 + (c - 2.0) * v / 3.0))
                  : w * std::expm1(c * std::log1p(v));
  } else {
    dw = std::pow(delta, c);
  }
  const double w1 = w + dw;
  if (!(w1 < 1e300)) return C - u;
  return C * dw / ((1.0 + w) * (1.0 + w1));
}

class Nitzler final : public PhaseModel {
 public:
  explicit Nitzler(const Params& p) : p_(p) {}

  void update(PhaseState& s, const double* T_prev_K, const double* T_new_K, double dt_s, const std::uint32_t* idx,
              std::size_t n) const override {
    if (!(dt_s > 0)) throw std::invalid_argument("kinetics update: dt_s must be > 0");
    advance_batch(*this, p_, s, T_prev_K, T_new_K, dt_s, idx, n);
  }
  std::string_view name() const override { return "nitzler"; }
  const Params& params() const override { return p_; }

  void substep(Local& x, double Ta, double Tb, Substep st) const {
    const double h = st.h;
    const double cap = p_.nz_alpha_cap;
    const double Xa_eq = alpha_eq_nitzler(Tb, p_.nz_eq_rate_per_K, p_.nz_eq_T_K, cap);
    const double k_as = p_.nz_k_as_per_s / (1.0 + std::exp(-p_.nz_k_as_slope_per_K * (Tb - p_.nz_k_as_T_half_K)));
    int parts = 1;
    if (x.m > 0 && k_as * h > kCouplingTol)
      parts = std::min(kMaxCouplingSplit, static_cast<int>(std::ceil(k_as * h / kCouplingTol)));
    for (int i = 0; i < parts; ++i) diffuse(x, Tb, h / parts, Xa_eq, k_as);
    apply_caps(x, Tb);
    instantaneous_martensite(x, Ta, Tb, Xa_eq);
  }

 private:
  void diffuse(Local& x, double T, double h, double Xa_eq, double k_as) const {
    const double cap = p_.nz_alpha_cap;
    const double as = x.gb + x.w;
    const double Xa = as + x.m;
    if (Xa < Xa_eq) {  // beta -> alpha_s
      const double eps = p_.nz_seed;
      const double d = closed_form_increment(as + eps, Xa_eq - x.m + eps, k_as * h, p_.nz_c_a);
      add_stable(x, std::min(d, x.b), T);
    } else if (Xa > Xa_eq && as > 0) {  // alpha_s -> beta
      const double u = std::max(cap - Xa, 0.0);
      const double d = closed_form_increment(u, cap - Xa_eq, p_.nz_k_beta_ratio * k_as * h, p_.nz_c_b);
      remove_stable(x, std::min(d, as));
    }
    if (x.m > 0) {  // alpha_m -> alpha_s
      const double s = x.gb + x.w;
      const double d = std::min(closed_form_increment(s, s + x.m, k_as * h, p_.nz_c_a), x.m);
      x.m -= d;
      x.w += d;
    }
  }

  // X_as + X_am <= 0.9 (scaled together) and the high-temperature damping of alpha_s
  // (Proell eq. 28, sigmoid(0.1 (1373 K - T))), read as a cap 0.9 * sigmoid on X_as so that it
  // does not depend on the step (the reference code multiplies X_as by it every step).
  void apply_caps(Local& x, double T) const {
    const double cap = p_.nz_alpha_cap;
    const double total = x.gb + x.w + x.m;
    if (total > cap) {
      const double s = cap / total;
      x.b += total - cap;
      x.gb *= s;
      x.w *= s;
      x.m *= s;
    }
    const double as_cap = cap / (1.0 + std::exp(-p_.nz_damp_slope_per_K * (p_.nz_damp_T_K - T)));
    const double as = x.gb + x.w;
    if (as > as_cap) remove_stable(x, as - as_cap);
  }

  // Martensite is instantaneous: on cooling it rises to X_am,eq = KM'(T) (0.9 - X_as)/0.9,
  // on heating what exceeds X_a,eq - X_as returns to beta.
  void instantaneous_martensite(Local& x, double Ta, double Tb, double Xa_eq) const {
    const double cap = p_.nz_alpha_cap;
    const double as = x.gb + x.w;
    if (Tb < Ta) {
      const double km = std::clamp(-std::expm1(-p_.nz_am_b_per_K * (p_.nz_am_T_K - Tb)), 0.0, cap);
      const double am_eq = km * (cap - as) / cap;
      if (am_eq > x.m) {
        const double d = std::min(am_eq - x.m, x.b);
        x.m += d;
        x.b -= d;
      }
    } else if (Tb > Ta) {
      const double d = std::max(-x.m, std::min(Xa_eq - as - x.m, 0.0));
      x.m += d;
      x.b -= d;
    }
  }

  void add_stable(Local& x, double d, double T) const {
    (T >= p_.nz_gb_above_K ? x.gb : x.w) += d;
    x.b -= d;
  }

  static void remove_stable(Local& x, double d) {
    const double d_w = std::min(d, x.w);
    const double d_gb = std::min(d - d_w, x.gb);
    x.w -= d_w;
    x.gb -= d_gb;
    x.b += d_w + d_gb;
  }

  Params p_;
};

}  // namespace

std::unique_ptr<PhaseModel> make_nitzler_model(const Params& p) { return std::make_unique<Nitzler>(p); }

}  // namespace lpbf::kinetics
