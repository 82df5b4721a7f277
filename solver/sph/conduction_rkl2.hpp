#pragma once
// numerics.conduction_integrator = "rkl2": the conduction module's step past the explicit bound.
// The step is no longer C_d rho c h^2 / k but the smallest of the other modules' bounds and
// two accuracy bounds of its own:
//  - stages: at most numerics.rkl2_max_stages RKL2 stages, i.e. (s^2 + s - 2) / 4 explicit
//    steps of dt_FE = C_d h^2 min(rho c / k) over [T_initial, T_cap] (rkl2.hpp: a stage keeps
//    the step's k, so the bound must hold at whatever T the stage reaches; under the laser the
//    explicit bound is at the cap too);
//  - cooling: a particle's temperature falls by at most numerics.rkl2_max_cooling_K per step,
//    and by at most numerics.rkl2_front_cooling_K where the fall crosses [solidus - 25 K,
//    liquidus] (the solidification front: the cooling rate at the solidus is read from a 10 K
//    secant, and a step across the kink at the solidus averages it with the slow mushy zone).
//    Both from the last step's largest drop; the step grows by at most 2x per step. Cooling is
//    what the cooling rates, the crossings and the phase model read; heating is bounded by the
//    laser's travel per step.
// Conductivity: the stages hold one k per particle, evaluated at its mid-step temperature
// extrapolated from the last step (T + (dt / 2) (T - T_prev) / dt_last, within [T_initial,
// T_cap]), not at the step's start: under the laser a particle heats by up to ~1000 K in a step
// and k(T) of Ti-6Al-4V doubles from 300 K to the solidus, so the start's k under-conducts the
// heating (on the test plate scene +1.6 % melted volume against explicit at C_d = 0.01; with the
// mid-step k, 0.0 %). It is one k per step, fixed over the stages, so the stability argument
// above is unchanged.
// The laser and radiation are evaluated once at the step's start and held over its stages
// (rkl2.hpp). The plate sink, whose loss grows with the face temperature steeply enough that,
// held, it bounded the step at ~4.5 explicit steps, is a StageSource published by plate_sink:
// the stages evaluate it with the conduction sweep, and the stage count covers its rate on top
// of conduction's spectrum (Gershgorin: span(s) >= tau / dt_FE + tau rate / 2, dt_FE being
// below the forward-Euler limit 2 / lambda_max).
//
// Active set: each stage carries heat one neighbour shell, so a step of s stages reaches s
// shells where the explicit step reaches one: before the step every hot particle gets s shells
// of members around it (the explicit path keeps one), the step's whole domain of dependence.
// With fewer (two) a 15-stage step at p = 5 um under a fresh laser spot sent 1.6e-3 of the
// energy past the set (heat the particles outside never received).
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/core/module.hpp"
#include "solver/sph/rkl2.hpp"

namespace lpbf::sph {

class Rkl2Stepper {
 public:
  explicit Rkl2Stepper(const core::SimulationState& s);
  // Largest step for the current state.
  double bound_s(const core::SimulationState& s) const;
  // Stages for a step of dt_s (with the published stage source's rate, if any).
  int stages_for(const core::SimulationState& s, double dt_s) const;
  core::EnthalpyUpdate advance(core::SimulationState& s, const ConductionSweep& sweep, bool volume_follows_density);
  double dt_fe_s() const { return dt_fe_s_; }
  nlohmann::json report() const;
  std::size_t bytes() const { return scratch_.bytes() + level_.size() * sizeof(std::int16_t); }

 private:
  void widen_active_set(core::SimulationState& s, int shells);
  // k of every row at its mid-step temperature, extrapolated from the last step's change.
  void predict_conductivity(core::SimulationState& s, double dt_s) const;
  double dt_fe_s_;
  int max_stages_;
  double max_cooling_K_, front_cooling_K_;
  double front_lo_K_, front_hi_K_;
  double T_lo_K_;
  Rkl2Scratch scratch_;
  std::vector<std::int16_t> level_;     // shells of members owed around a particle (-1: none)
  std::vector<std::uint32_t> queue_;
  double last_dt_s_ = 0.0, last_drop_K_ = 0.0, last_front_drop_K_ = 0.0;
  std::size_t steps_ = 0, stages_total_ = 0;
  int stages_max_seen_ = 0;
  double span_max_seen_ = 0.0;
};

}  // namespace lpbf::sph
