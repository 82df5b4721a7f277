#include "solver/sph/conduction_rkl2.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "solver/base/parallel.hpp"

namespace lpbf::sph {

namespace {
double lowest_T_K(const core::SimulationState& s) {
  const auto& c = s.config;
  return std::min({c.initial_T_K, c.plate_T_K, c.ambient_T_K});
}
double forward_euler_dt_s(const core::SimulationState& s) {
  const auto& c = s.config;
  return c.conduction_dt_factor * s.material->min_rhoc_over_k(lowest_T_K(s), s.material->cap_K()) * c.h_m() * c.h_m();
}
}  // namespace

Rkl2Stepper::Rkl2Stepper(const core::SimulationState& s)
    : dt_fe_s_(forward_euler_dt_s(s)),
      max_stages_(static_cast<int>(s.scene.at("numerics").at("rkl2_max_stages").get<long long>())),
      max_cooling_K_(s.scene.at("numerics").at("rkl2_max_cooling_K").get<double>()),
      front_cooling_K_(s.scene.at("numerics").at("rkl2_front_cooling_K").get<double>()),
      front_lo_K_(s.material->solidus_K() - 25.0),
      front_hi_K_(s.material->liquidus_K()),
      T_lo_K_(lowest_T_K(s)) {}

int Rkl2Stepper::stages_for(const core::SimulationState& s, double dt) const {
  const StageSource* src = s.published.get<StageSource>();
  return rkl2_stages_for(dt / dt_fe_s_ + (src ? 0.5 * dt * src->rate_per_s(dt) : 0.0));
}

double Rkl2Stepper::bound_s(const core::SimulationState& s) const {
  double dt = dt_fe_s_ * rkl2_span(max_stages_);
  // With a stage source, shrink until max_stages covers it too (its rate falls with dt, so a
  // few bisections of the factor suffice; the result errs low).
  if (stages_for(s, dt) > max_stages_) {
    double lo = 0.0, hi = dt;
    for (int i = 0; i < 40; ++i) {
      const double mid = 0.5 * (lo + hi);
      (stages_for(s, mid) > max_stages_ ? hi : lo) = mid;
    }
    dt = lo;
  }
  if (last_dt_s_ <= 0.0) return dt;
  const auto rule = [&](double limit_K, double drop_K) {
    return drop_K > 0.0 ? last_dt_s_ * std::min(2.0, limit_K / drop_K) : 2.0 * last_dt_s_;
  };
  return std::min({dt, rule(max_cooling_K_, last_drop_K_), rule(front_cooling_K_, last_front_drop_K_)});
}

void Rkl2Stepper::widen_active_set(core::SimulationState& s, int shells) {
  auto& act = s.active;
  if (!act.tracking() || !s.neighbours) return;
  const auto& p = s.particles;
  if (level_.size() != p.n) level_.assign(p.n, -1);
  const double T_ref = act.T_ref_K(), thr = act.threshold_K();
  const std::size_t n0 = act.size();
  const std::uint32_t* rows = act.rows();
  queue_.clear();
  for (std::size_t i = 0; i < n0; ++i) {
    const std::uint32_t a = rows[i];
    if (level_[a] < shells && (p.power_W[a] != 0.0 || std::abs(p.T_K[a] - T_ref) > thr)) {
      level_[a] = static_cast<std::int16_t>(shells);
      queue_.push_back(a);
    }
  }
  const auto& pl = *s.neighbours;
  for (std::size_t q = 0; q < queue_.size(); ++q) {   // grows while it runs
    const std::uint32_t a = queue_[q];
    const std::int16_t L = level_[a];
    act.activate(a);   // its neighbours join
    if (L <= 1) continue;
    for (std::size_t j = pl.row_start[a]; j < pl.ends()[a]; ++j) {
      const std::uint32_t b = pl.col[j];
      if (level_[b] < L - 1) {
        level_[b] = static_cast<std::int16_t>(L - 1);
        queue_.push_back(b);
      }
    }
  }
}

void Rkl2Stepper::predict_conductivity(core::SimulationState& s, double dt) const {
  if (last_dt_s_ <= 0.0) return;
  auto& p = s.particles;
  const core::Material& mat = *s.material;
  const std::uint32_t* rows = s.active.rows();
  const std::size_t n = s.active.size();
  const double ahead = 0.5 * dt / last_dt_s_, lo = T_lo_K_, hi = mat.cap_K();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t a = rows[i];
    if (p.flags[a] & core::flag::fixed_T) continue;
    const double T = p.T_K[a];
    p.k_W_per_mK[a] = mat.k(std::clamp(T + ahead * (T - p.T_prev_K[a]), lo, hi));
  }
}

core::EnthalpyUpdate Rkl2Stepper::advance(core::SimulationState& s, const ConductionSweep& sweep,
                                          bool volume_follows_density) {
  const double dt_fe = dt_fe_s_;
  const double dt = s.dt_s;
  const int stages = stages_for(s, dt);
  widen_active_set(s, stages);
  auto& act = s.active;
  predict_conductivity(s, dt);
  const core::HotBand band{act.pending_flags(), act.T_ref_K(), act.threshold_K()};
  const auto u = rkl2_advance(s.particles, *s.material, sweep, dt, stages, act.rows(), act.size(), scratch_, band,
                              volume_follows_density, s.published.get<StageSource>());
  const auto& p = s.particles;
  const std::uint32_t* rows = act.rows();
  const std::size_t n = act.size();
  double drop = 0.0, front = 0.0;
  const double lo = front_lo_K_, hi = front_hi_K_;
#pragma omp parallel for schedule(static) reduction(max : drop, front) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const double T0 = p.T_prev_K[rows[i]], T1 = p.T_K[rows[i]];
    drop = std::max(drop, T0 - T1);
    if (T0 >= lo && T1 <= hi) front = std::max(front, T0 - T1);
  }
  last_drop_K_ = drop;
  last_front_drop_K_ = front;
  last_dt_s_ = dt;
  ++steps_;
  stages_total_ += static_cast<std::size_t>(stages);
  stages_max_seen_ = std::max(stages_max_seen_, stages);
  span_max_seen_ = std::max(span_max_seen_, dt / dt_fe);
  return u;
}

nlohmann::json Rkl2Stepper::report() const {
  return {{"dt_fe_s", dt_fe_s_},
          {"max_stages", max_stages_},
          {"max_cooling_K", max_cooling_K_},
          {"front_cooling_K", front_cooling_K_},
          {"stages_mean", steps_ ? double(stages_total_) / double(steps_) : 0.0},
          {"stages_max", stages_max_seen_},
          {"sweeps", stages_total_},
          {"explicit_steps_per_step_max", span_max_seen_}};
}

}  // namespace lpbf::sph
