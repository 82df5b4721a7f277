// The four-phase Murgau et al. 2012 model (physics.md 1.2-1.8): equilibrium alpha(T), JMAK
// with fictitious-time additivity for alpha_gb then alpha_wid, Koistinen-Marburger martensite
// with the Ahmed & Rack cooling-rate gates, and on heating the self-consistent alpha'
// decomposition followed by parabolic dissolution of alpha_wid, then alpha_gb.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "solver/kinetics/batch.hpp"
#include "solver/kinetics/equilibrium.hpp"
#include "solver/kinetics/jmak.hpp"
#include "solver/kinetics/models.hpp"

namespace lpbf::kinetics {

namespace {

// Sequential alpha_gb / alpha_wid growth is a Lie splitting of two JMAK flows sharing one
// progress variable: exact when one of them is negligible, first order in the step otherwise.
// When both grow, the splitting error of the sub-step is estimated from the other order (half
// the difference of gb-then-wid and wid-then-gb in either phase) and the sub-step is split
// until the estimated error per second of hold is below kSplitTolPerS (fraction of the
// solid), which bounds the error of a whole hold whatever the caller's step, so isothermal
// holds do not depend on it (physics.md 1.11 item 1). SPH-sized steps do not trigger it
// (increments below kSplitSkipL; the Lie error falls with the square of the step).
constexpr double kSplitTolPerS = 2e-7;
constexpr double kSplitSkipL = 1e-9;
constexpr int kMaxSplit = 20000;

class Murgau final : public PhaseModel {
 public:
  explicit Murgau(const Params& p)
      : p_(p),
        time_unit_per_s_(p.decomposition_time_unit == TimeUnit::minutes ? 1.0 / 60.0 : 1.0),
        ln_dissolution_a_(std::log(p.dissolution_a)) {}

  void update(PhaseState& s, const double* T_prev_K, const double* T_new_K, double dt_s, const std::uint32_t* idx,
              std::size_t n) const override {
    if (!(dt_s > 0)) throw std::invalid_argument("kinetics update: dt_s must be > 0");
    advance_batch(*this, p_, s, T_prev_K, T_new_K, dt_s, idx, n);
  }
  std::string_view name() const override { return "murgau"; }
  const Params& params() const override { return p_; }

  // One sub-step from Ta to Tb over h seconds (physics.md 1.8, with the martensite change
  // noted at form_martensite).
  void substep(Local& x, double Ta, double Tb, double h) const {
    if (p_.above_transus == AboveTransus::reset && Tb >= p_.beta_transus_K) {
      set_beta(x);
      return;
    }
    const double Xa_eq = alpha_eq(p_, Tb);
    const double Xb_eq = 1.0 - Xa_eq;
    // The state, not the sign of dT/dt, selects decomposition or recovery of beta.
    if (x.b > Xb_eq || (x.b == Xb_eq && Tb < Ta)) {
      if (p_.diffusional) grow_diffusional(x, Tb, h, Xa_eq);
    } else {
      decompose_martensite(x, Tb, h, Xb_eq);
      dissolve_alpha(x, Tb, h, Xb_eq);
    }
    if (Tb <= p_.Ms_K && x.rate > p_.martensite_partial_rate_K_per_s) form_martensite(x, Tb, Xb_eq);
  }

 private:
  // alpha_gb and alpha_wid grow towards X_a,eq * A, A = beta + alpha_gb + alpha_wid, each with
  // its own k(T), n(T) applied to the total diffusional progress (physics.md 1.3, 1.4).
  void grow_diffusional(Local& x, double T, double h, double Xa_eq) const {
    const double target = Xa_eq * (x.b + x.gb + x.w);
    if (!(x.gb + x.w < target)) return;
    const bool gb_on = nose_active(p_.nose_gb, T, p_.beta_transus_K);
    const bool w_on = nose_active(p_.nose_wid, T, p_.beta_transus_K);
    if (!gb_on && !w_on) return;
    const JmakRate r_gb = gb_on ? nose_rate(p_.nose_gb, T) : JmakRate{};
    const JmakRate r_w = w_on ? nose_rate(p_.nose_wid, T) : JmakRate{};

    if (p_.alpha_split == AlphaSplit::parallel) {
      // Reference code: both increments from the old state; the total may overshoot the
      // target by one increment (only beta >= 0 is enforced).
      const double Xd = x.gb + x.w;
      const double L = -std::log1p(-Xd / target);
      const double room = target - Xd;
      const double d_gb = gb_on ? -room * std::expm1(-jmak_delta_L(L, r_gb, h)) : 0.0;
      const double d_w = w_on ? -room * std::expm1(-jmak_delta_L(L, r_w, h)) : 0.0;
      const double scale = d_gb + d_w > x.b ? x.b / (d_gb + d_w) : 1.0;
      x.gb += d_gb * scale;
      x.w += d_w * scale;
      x.b -= (d_gb + d_w) * scale;
      return;
    }
    const Local start = x;
    const double both = sequential_growth(x, target, h, gb_on, r_gb, w_on, r_w, true);
    if (!(both > kSplitSkipL)) return;
    Local other = start;
    sequential_growth(other, target, h, gb_on, r_gb, w_on, r_w, false);
    const double err = 0.5 * std::max(std::abs(other.gb - x.gb), std::abs(other.w - x.w));
    const double tol = kSplitTolPerS * h;
    if (!(err > tol)) return;
    x = start;
    const int parts = std::min(kMaxSplit, static_cast<int>(std::ceil(err / tol)));
    for (int i = 0; i < parts; ++i) sequential_growth(x, target, h / parts, gb_on, r_gb, w_on, r_w, true);
  }

  // alpha_gb first (or alpha_wid first, for the error estimate), the second phase from the
  // updated progress; never beyond the target. Returns the smaller of the two L increments.
  static double sequential_growth(Local& x, double target, double h, bool gb_on, JmakRate r_gb, bool w_on,
                                  JmakRate r_w, bool gb_first) {
    double dL_gb = 0, dL_w = 0;
    if (gb_first && gb_on) dL_gb = grow_one(x, x.gb, target, r_gb, h);
    if (w_on) dL_w = grow_one(x, x.w, target, r_w, h);
    if (!gb_first && gb_on) dL_gb = grow_one(x, x.gb, target, r_gb, h);
    return gb_on && w_on ? std::min(dL_gb, dL_w) : 0.0;
  }

  static double grow_one(Local& x, double& phase, double target, JmakRate r, double h) {
    const double Xd = x.gb + x.w;
    if (!(Xd < target)) return 0.0;
    const double L = -std::log1p(-Xd / target);
    const double dL = jmak_delta_L(L, r, h);
    const double d = -(target - Xd) * std::expm1(-dL);
    phase += d;
    x.b -= d;
    return dL;
  }

  // Koistinen-Marburger below Ms with the Ahmed & Rack gates (physics.md 1.5); martensite
  // never decreases here. Applied on every sub-step below Ms while the smoothed rate exceeds
  // the lower gate, not only in the beta-decomposition branch: otherwise formation stops when
  // beta reaches X_b,eq (354 K for b = 0.005) and a quench would end at 0.9157 instead of the
  // KM value 0.9355 (physics.md 1.11 item 4).
  void form_martensite(Local& x, double T, double Xb_eq) const {
    const double f = km_fraction(T, p_.Ms_K, p_.km_b_per_K);
    const double parent = x.rate > p_.martensite_full_rate_K_per_s ? x.b + x.m : x.b + x.m - Xb_eq;
    const double target = f * parent;
    if (!(target > x.m)) return;
    const double d = std::min(target - x.m, x.b);
    x.m += d;
    x.b -= d;
    x.m0 = x.m;  // new martensite: its decomposition clock restarts
  }

  // alpha' -> alpha_wid + beta, the self-consistent JMAK form of physics.md 1.6(1): alpha'
  // relaxes from X_m0 towards X_m,eq = min(KM(T), X_m) as X_m,eq + (X_m0 - X_m,eq) exp(-k t^n).
  void decompose_martensite(Local& x, double T, double h, double Xb_eq) const {
    if (!(x.m > 0)) return;
    const double Xm_eq = std::min(km_fraction(T, p_.Ms_K, p_.km_b_per_K), x.m);
    const double excess = x.m - Xm_eq;
    if (!(excess > 0)) return;
    x.m0 = std::max(x.m0, x.m);
    const double L = -std::log(excess / (x.m0 - Xm_eq));
    const double dL = jmak_delta_L(L, decomposition_rate(T), h * time_unit_per_s_);
    const double d = -excess * std::expm1(-dL);
    x.m -= d;
    x.w += d * (1.0 - Xb_eq);
    x.b += d * Xb_eq;
  }

  // Parabolic (diffusion-controlled) dissolution, Kelly & Kampe 2004 (physics.md 1.6(2)):
  // beta grows as X_b,eq f sqrt(t) until t_crit = f^-2; alpha_wid goes first, then alpha_gb;
  // alpha' is never removed here.
  void dissolve_alpha(Local& x, double T, double h, double Xb_eq) const {
    if (!(x.gb + x.w > 0) || !(x.b < Xb_eq)) return;
    const double f = std::exp(ln_dissolution_a_ + p_.dissolution_p * std::log(T));
    const double ratio = x.b / (Xb_eq * f);
    const double t_next = ratio * ratio + h;
    const double Xa_target = t_next * f * f >= 1.0 ? 1.0 - Xb_eq : 1.0 - Xb_eq * f * std::sqrt(t_next);
    double excess = x.gb + x.w + x.m - Xa_target;
    if (!(excess > 0)) return;
    const double d_w = std::min(excess, x.w);
    excess -= d_w;
    const double d_gb = std::min(excess, x.gb);
    x.w -= d_w;
    x.gb -= d_gb;
    x.b += d_w + d_gb;
  }

  // k_m(T), n_m(T): linear in T between table rows, constant outside (physics.md 1.6(1)).
  JmakRate decomposition_rate(double T) const {
    const auto& Ts = p_.decomp_T_K;
    const std::size_t last = Ts.size() - 1;
    if (T <= Ts[0]) return {std::log(p_.decomp_k[0]), p_.decomp_n[0]};
    if (T >= Ts[last]) return {std::log(p_.decomp_k[last]), p_.decomp_n[last]};
    std::size_t i = 0;
    while (T >= Ts[i + 1]) ++i;
    const double f = (T - Ts[i]) / (Ts[i + 1] - Ts[i]);
    const double k = p_.decomp_k[i] + f * (p_.decomp_k[i + 1] - p_.decomp_k[i]);
    const double n = p_.decomp_n[i] + f * (p_.decomp_n[i + 1] - p_.decomp_n[i]);
    return {std::log(k), n};
  }

  Params p_;
  double time_unit_per_s_;
  double ln_dissolution_a_;
};

}  // namespace

std::unique_ptr<PhaseModel> make_murgau_model(const Params& p) { return std::make_unique<Murgau>(p); }

}  // namespace lpbf::kinetics
