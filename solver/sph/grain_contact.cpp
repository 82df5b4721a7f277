#include "solver/sph/grain_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <nlohmann/json.hpp>

#include "solver/sph/flow_region.hpp"
#include "solver/core/kernels.hpp"

namespace lpbf::sph {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
using Eigen::Vector3d;

double number_or(const nlohmann::json& scene, const char* table, const char* key, double fallback) {
  if (!scene.contains(table) || !scene.at(table).contains(key) || scene.at(table).at(key).is_null()) return fallback;
  return scene.at(table).at(key).get<double>();
}

std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) {
  return i < j ? (std::uint64_t(i) << 32) | j : (std::uint64_t(j) << 32) | i;
}
std::uint64_t body_key(std::int32_t a, std::int32_t b) {
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

// Minimum-image separation x_i - x_j.
Vector3d separation(const neighbors::Box& box, const core::ParticleStore& p, std::uint32_t i, std::uint32_t j) {
  return {box.wrap(0, p.x_m[i] - p.x_m[j]), box.wrap(1, p.y_m[i] - p.y_m[j]), p.z_m[i] - p.z_m[j]};
}

double wrap_into(const neighbors::Box& box, int axis, double x) {
  if (!box.periodic[axis]) return x;
  const double L = box.length(axis);
  return x - L * std::floor((x - box.lo[axis]) / L);
}
}  // namespace

Vector3d RigidBody::omega() const {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return R * (inertia_body_inv * (R.transpose() * L));
}

GrainContactModule::GrainContactModule(core::SimulationState& s)
    : spacing_m_(s.config.spacing_m), skin_m_(s.config.verlet_skin_ratio * s.config.spacing_m), h_m_(s.config.h_m()) {
  auto& p = s.particles;
  p.require(core::Field::velocity, "grain_contact");
  p.require(core::Field::force, "grain_contact");
  law_.friction = number_or(s.scene, "powder", "friction", 0.4);
  law_.damping_ratio = dem::damping_ratio_for_restitution(number_or(s.scene, "powder", "restitution", 0.5), true);
  law_.clamp_tension = true;
  law_.rolling_friction = 0.0;    // a cluster resists rolling by touching at several particles
  law_.cohesion_J_per_m3 = 0.0;   // cohesionless; powder.cohesion_J_per_m3 shapes the bed only
  // Twice the bed's: at 20 sub-steps per contact nine lattice pairs engaging at once return e_n
  // 5 % low (0.474 for 0.5); at 40, within 1 %.
  steps_per_contact_ = 2.0 * number_or(s.scene, "powder", "steps_per_contact", 20.0);
  const auto g = s.scene.at("domain").at("gravity_m_per_s2").get<std::vector<double>>();
  gravity_ = {g.at(0), g.at(1), g.at(2)};

  std::int32_t top = -1;
  for (std::int32_t id : p.grain_id) top = std::max(top, id);
  bodies_.resize(static_cast<std::size_t>(top + 1));
  for (std::uint32_t i = 0; i < p.n; ++i)
    if (p.grain_id[i] >= 0) bodies_[static_cast<std::size_t>(p.grain_id[i])].particles.push_back(i);
  double mass = 0.0;
  std::size_t count = 0;
  for (std::size_t b = 0; b < bodies_.size(); ++b) {
    if (bodies_[b].particles.empty()) continue;
    rebuild_body(s, static_cast<std::int32_t>(b));
    bodies_[b].awake = false;   // a bed starts settled: only melt wakes it
    mass += bodies_[b].mass_kg;
    ++count;
  }
  rebuilt_bodies_ = 0;
  const double automatic = count ? (mass / double(count)) * kGrainReferenceSpeed_m_per_s * kGrainReferenceSpeed_m_per_s /
                                       std::pow(kGrainReferenceOverlap * spacing_m_, 2)
                                 : 1.0;
  stiffness_N_per_m_ = number_or(s.scene, "powder", "stiffness_N_per_m", automatic);
  law_.stiffness_N_per_m = stiffness_N_per_m_;
  std::size_t bytes = bodies_.size() * sizeof(RigidBody);
  for (const auto& b : bodies_) bytes += b.particles.size() * sizeof(std::uint32_t) + b.offset_body.size() * sizeof(Vector3d);
  p.registry.record("grain_contact.bodies", "grain_contact", bytes);
  s.published.set<FlowSolids>(this);
}

void GrainContactModule::rebuild_body(core::SimulationState& s, std::int32_t id) {
  auto& b = bodies_[static_cast<std::size_t>(id)];
  const auto& p = s.particles;
  b.offset_body.clear();
  b.mass_kg = 0.0;
  b.x.setZero();
  b.v.setZero();
  b.L.setZero();
  b.q = Eigen::Quaterniond::Identity();
  b.radius_m = 0.0;
  b.quiet_steps = 0;
  if (b.particles.empty()) {
    b.awake = false;
    b.inertia_body_inv.setZero();
    return;
  }
  // Centre of mass by minimum image about the first particle (a body may straddle a periodic side).
  const std::uint32_t ref = b.particles.front();
  Vector3d sum = Vector3d::Zero(), momentum = Vector3d::Zero();
  for (std::uint32_t i : b.particles) {
    const double m = p.mass_kg[i];
    b.mass_kg += m;
    sum += m * separation(s.box, p, i, ref);
    momentum += m * Vector3d(p.vx_m_per_s[i], p.vy_m_per_s[i], p.vz_m_per_s[i]);
  }
  const Vector3d c = sum / b.mass_kg;
  b.x = {wrap_into(s.box, 0, p.x_m[ref] + c.x()), wrap_into(s.box, 1, p.y_m[ref] + c.y()), p.z_m[ref] + c.z()};
  b.v = momentum / b.mass_kg;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  b.offset_body.reserve(b.particles.size());
  for (std::uint32_t i : b.particles) {
    const double m = p.mass_kg[i];
    const Vector3d r = separation(s.box, p, i, ref) - c;
    b.offset_body.push_back(r);
    b.L += m * r.cross(Vector3d(p.vx_m_per_s[i], p.vy_m_per_s[i], p.vz_m_per_s[i]));
    I += m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
    I += m * spacing_m_ * spacing_m_ / 6.0 * Eigen::Matrix3d::Identity();   // the particle's own cube
    b.radius_m = std::max(b.radius_m, r.norm());
  }
  b.radius_m += 0.5 * spacing_m_;
  b.inertia_body_inv = I.inverse();
  b.awake = true;
  ++rebuilt_bodies_;
}

void GrainContactModule::apply_regroups(core::SimulationState& s) {
  std::vector<std::int32_t> dirty;
  for (const auto& r : s.regrouped) {
    if (r.from >= 0) {
      auto& list = bodies_[static_cast<std::size_t>(r.from)].particles;
      list.erase(std::remove(list.begin(), list.end(), r.particle), list.end());
      dirty.push_back(r.from);
    }
    if (r.to >= 0) {
      if (static_cast<std::size_t>(r.to) >= bodies_.size()) bodies_.resize(static_cast<std::size_t>(r.to) + 1);
      bodies_[static_cast<std::size_t>(r.to)].particles.push_back(r.particle);
      dirty.push_back(r.to);
    }
  }
  std::sort(dirty.begin(), dirty.end());
  dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
  for (std::int32_t id : dirty) rebuild_body(s, id);
}

void GrainContactModule::wake(const core::SimulationState& s) {
  touched_.assign(bodies_.size(), 0);
  moving_.assign(bodies_.size(), 0);
  resting_.assign(bodies_.size(), 0);
  // Solids the melt touches are the walls of melt_flow's region.
  if (const FlowRegion* flow = s.published.get<FlowRegion>())
    for (std::size_t w = flow->fluid_rows(); w < flow->rows(); ++w) {
      const std::int32_t id = s.particles.grain_id[flow->global[w]];
      if (id >= 0 && !bodies_[static_cast<std::size_t>(id)].particles.empty()) {
        bodies_[static_cast<std::size_t>(id)].awake = true;
        touched_[static_cast<std::size_t>(id)] = 1;
      }
    }
  awake_.clear();
  for (std::size_t b = 0; b < bodies_.size(); ++b)
    if (bodies_[b].awake && !bodies_[b].particles.empty()) {
      awake_.push_back(static_cast<std::int32_t>(b));
      moving_[b] = 1;
    }
}

void GrainContactModule::find_contacts(const core::SimulationState& s) {
  // Candidates for the whole thermal step from the conduction module's Verlet pairs: particles of
  // an awake body and of another solid body within p plus what the two can close in one step.
  const auto& p = s.particles;
  const auto& nb = *s.neighbours;
  const double reach = spacing_m_ + 0.25 * skin_m_, reach2 = reach * reach;
  pairs_.clear();
  const auto consider = [&](std::int32_t a, std::uint32_t i, std::uint32_t j) {
    const std::int32_t b = p.grain_id[j];
    if (b == a || b == core::kLiquidGrain || b == core::kDepartedGrain) return;
    if (b >= 0 && moving_[static_cast<std::size_t>(b)] && j < i) return;   // the pair once
    const Vector3d d = separation(s.box, p, i, j);
    if (d.squaredNorm() >= reach2) return;
    pairs_.push_back({i, j, a, b >= 0 ? b : -1, 0.0, Vector3d::Zero()});
  };
  // The Verlet list holds every pair within 2h at the step's start: while no body has gone
  // further than (2h - reach) / 2 in this step it holds every pair within reach. A body that sped
  // up within the step past that (the bound uses the last step's speed) gets a fresh search.
  const bool list_holds = 2.0 * step_travel_m_ < kKernelSupport * h_m_ - reach;
  if (list_holds) {
    for (std::int32_t a : awake_)
      for (std::uint32_t i : bodies_[static_cast<std::size_t>(a)].particles)
        for (std::size_t k = nb.row_start[i]; k < nb.ends()[i]; ++k) consider(a, i, nb.col[k]);
  } else {
    // Resting solids do not move within the step: one grid of every particle serves the step's
    // searches for them (awake bodies' entries in it are stale and skipped); the awake bodies'
    // particles get a small grid of their own at their current positions.
    ++fresh_searches_;
    if (!resting_grid_valid_) {
      resting_grid_.build({p.x_m.data(), p.y_m.data(), p.z_m.data(), p.n}, reach, s.box);
      resting_grid_valid_ = true;
    }
    awake_rows_.clear();
    for (std::int32_t a : awake_)
      for (std::uint32_t i : bodies_[static_cast<std::size_t>(a)].particles) awake_rows_.push_back(i);
    const std::size_t n = awake_rows_.size();
    awake_x_.resize(n);
    awake_y_.resize(n);
    awake_z_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      awake_x_[k] = p.x_m[awake_rows_[k]];
      awake_y_[k] = p.y_m[awake_rows_[k]];
      awake_z_[k] = p.z_m[awake_rows_[k]];
    }
    awake_grid_.build({awake_x_.data(), awake_y_.data(), awake_z_.data(), n}, reach, s.box);
    for (std::int32_t a : awake_)
      for (std::uint32_t i : bodies_[static_cast<std::size_t>(a)].particles) {
        resting_grid_.for_each_candidate(p.x_m[i], p.y_m[i], p.z_m[i], [&](std::uint32_t j) {
          const std::int32_t b = p.grain_id[j];
          if (!(b >= 0 && moving_[static_cast<std::size_t>(b)])) consider(a, i, j);
        });
        awake_grid_.for_each_candidate(p.x_m[i], p.y_m[i], p.z_m[i], [&](std::uint32_t k) {
          const std::uint32_t j = awake_rows_[k];
          if (j != i) consider(a, i, j);
        });
      }
  }
  max_pairs_ = std::max(max_pairs_, pairs_.size());
  // The stiffest contact this step can form: every candidate pair of a body pair engaged at once.
  per_body_pair_.clear();
  for (const auto& c : pairs_) ++per_body_pair_[body_key(c.a, c.b)];
  candidate_omega2_ = 0.0;
  for (const auto& c : pairs_) {
    const int n = per_body_pair_[body_key(c.a, c.b)];
    candidate_omega2_ = std::max(candidate_omega2_, n * stiffness_N_per_m_ / effective_mass(c.a, c.b));
  }
  // Contact time of the stiffest contact the candidates can form (none: free flight).
  contact_dt_s_ = candidate_omega2_ > 0.0 ? std::numbers::pi / std::sqrt(candidate_omega2_) / steps_per_contact_ : kInf;
  next_dt_s_ = v_max_ > 0.0 ? std::min(contact_dt_s_, 0.02 * spacing_m_ / v_max_) : contact_dt_s_;
  since_search_m_ = 0.0;
  ++contact_searches_;
}

double GrainContactModule::effective_mass(std::int32_t a, std::int32_t b) const {
  const double ma = bodies_[static_cast<std::size_t>(a)].mass_kg;
  if (b < 0 || !moving_[static_cast<std::size_t>(b)]) return ma;
  const double mb = bodies_[static_cast<std::size_t>(b)].mass_kg;
  return ma * mb / (ma + mb);
}

void GrainContactModule::place_particles(core::SimulationState& s, const RigidBody& b) const {
  auto& p = s.particles;
  const Eigen::Matrix3d R = b.q.toRotationMatrix();
  const Vector3d w = b.omega();
  for (std::size_t k = 0; k < b.particles.size(); ++k) {
    const std::uint32_t i = b.particles[k];
    const Vector3d r = R * b.offset_body[k];
    p.x_m[i] = wrap_into(s.box, 0, b.x.x() + r.x());
    p.y_m[i] = wrap_into(s.box, 1, b.x.y() + r.y());
    p.z_m[i] = b.x.z() + r.z();
    const Vector3d v = b.v + w.cross(r);
    p.vx_m_per_s[i] = v.x();
    p.vy_m_per_s[i] = v.y();
    p.vz_m_per_s[i] = v.z();
  }
}

void GrainContactModule::contact_loads(core::SimulationState& s, double dt) {
  const auto& p = s.particles;
  // Overlapping pairs and how many of them join each body pair (they share its damping).
  auto& per_body_pair = per_body_pair_;
  per_body_pair.clear();
  for (auto& c : pairs_) {
    const Vector3d d = separation(s.box, p, c.i, c.j);
    const double r = d.norm();
    c.overlap_m = spacing_m_ - r;
    if (c.overlap_m <= 0.0 || r == 0.0) continue;
    c.normal = d / r;
    ++per_body_pair[body_key(c.a, c.b)];
    resting_[static_cast<std::size_t>(c.a)] = 1;
    if (c.b >= 0) resting_[static_cast<std::size_t>(c.b)] = 1;
  }
  auto& F = force_;
  auto& T = torque_;
  F.assign(bodies_.size(), Vector3d::Zero());
  T.assign(bodies_.size(), Vector3d::Zero());
  history_next_.clear();
  for (const auto& c : pairs_) {
    if (c.overlap_m <= 0.0) continue;
    auto& A = bodies_[static_cast<std::size_t>(c.a)];
    const bool b_moves = c.b >= 0 && moving_[static_cast<std::size_t>(c.b)];
    const double m_eff = effective_mass(c.a, c.b);
    const int n = per_body_pair[body_key(c.a, c.b)];
    max_overlap_rel_ = std::max(max_overlap_rel_, c.overlap_m / spacing_m_);
    if (c.b >= 0 && !b_moves && c.overlap_m > kWakeOverlap * spacing_m_) {
      bodies_[static_cast<std::size_t>(c.b)].awake = true;   // pressed: moves from the next thermal step
    }
    // dem convention: A is the other solid (j), B the awake body's particle (i); force on B.
    dem::ContactPoint cp;
    cp.overlap = c.overlap_m;
    cp.normal = c.normal;
    cp.point = Vector3d(p.x_m[c.j], p.y_m[c.j], p.z_m[c.j]) + 0.5 * spacing_m_ * c.normal;
    const Vector3d v_rel(p.vx_m_per_s[c.i] - p.vx_m_per_s[c.j], p.vy_m_per_s[c.i] - p.vy_m_per_s[c.j],
                         p.vz_m_per_s[c.i] - p.vz_m_per_s[c.j]);
    const std::uint64_t key = pair_key(c.i, c.j);
    auto it = history_.find(key);
    dem::ContactHistory h = it == history_.end() ? dem::ContactHistory{} : it->second;
    const auto load = dem::contact_force(law_, cp, v_rel, Vector3d::Zero(), m_eff / n, 0.5 * spacing_m_, dt, h);
    history_next_[key] = h;
    // Lever arms from the particle centres: exact for the normal force (along the line of centres).
    const Vector3d ri(s.box.wrap(0, p.x_m[c.i] - A.x.x()), s.box.wrap(1, p.y_m[c.i] - A.x.y()), p.z_m[c.i] - A.x.z());
    F[static_cast<std::size_t>(c.a)] += load.force;
    T[static_cast<std::size_t>(c.a)] += (ri - 0.5 * spacing_m_ * c.normal).cross(load.force);
    if (b_moves) {
      const auto& B = bodies_[static_cast<std::size_t>(c.b)];
      const Vector3d rj(s.box.wrap(0, p.x_m[c.j] - B.x.x()), s.box.wrap(1, p.y_m[c.j] - B.x.y()), p.z_m[c.j] - B.x.z());
      F[static_cast<std::size_t>(c.b)] -= load.force;
      T[static_cast<std::size_t>(c.b)] -= (rj + 0.5 * spacing_m_ * c.normal).cross(load.force);
    }
  }
  history_.swap(history_next_);
}

void GrainContactModule::kick(double half_dt) {
  for (std::size_t k = 0; k < awake_.size(); ++k) {
    const auto id = static_cast<std::size_t>(awake_[k]);
    auto& b = bodies_[id];
    b.v += half_dt * (gravity_ + (force_[id] + melt_force_[id]) / b.mass_kg);
    b.L += half_dt * (torque_[id] + melt_torque_[id]);
  }
}

void GrainContactModule::sub_step(core::SimulationState& s, double dt) {
  // Velocity Verlet, as solver/dem's World: half kick, drift (rotation at the midpoint angular
  // velocity), loads at the new positions, half kick.
  kick(0.5 * dt);
  for (std::int32_t id : awake_) {
    auto& b = bodies_[static_cast<std::size_t>(id)];
    b.x += dt * b.v;
    const Vector3d w0 = b.omega();
    RigidBody half = b;
    const double a0 = 0.5 * dt * w0.norm();
    if (a0 > 0.0) half.q = Eigen::Quaterniond(Eigen::AngleAxisd(a0, w0.normalized())) * b.q;
    const Vector3d w = half.omega();
    const double angle = w.norm() * dt;
    if (angle > 0.0) b.q = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, w.normalized())) * b.q).normalized();
    place_particles(s, b);
  }
  contact_loads(s, dt);
  kick(0.5 * dt);
  double v_max = 0.0;
  for (std::int32_t id : awake_) {
    const auto& b = bodies_[static_cast<std::size_t>(id)];
    place_particles(s, b);   // material velocities at the end of the sub-step
    v_max = std::max(v_max, b.v.norm() + b.omega().norm() * b.radius_m);
  }
  v_max_ = v_max;
  max_speed_m_per_s_ = std::max(max_speed_m_per_s_, v_max);
  // Next sub-step: an approach of at most 0.02 p (the contact time bound is the step's).
  next_dt_s_ = v_max > 0.0 ? std::min(contact_dt_s_, 0.02 * spacing_m_ / v_max) : contact_dt_s_;
  ++sub_steps_;
  dt_min_s_ = sub_steps_ == 1 ? dt : std::min(dt_min_s_, dt);
}

void GrainContactModule::launch(core::SimulationState& s, std::int32_t id, const Vector3d& v) {
  auto& b = bodies_.at(static_cast<std::size_t>(id));
  b.awake = true;
  b.quiet_steps = 0;
  b.v = v;
  place_particles(s, b);
  v_max_ = std::max(v_max_, v.norm());
  v_rel_max_ = std::max(v_rel_max_, v.norm());
  awake_.push_back(id);   // so that the next step's bound sees it
}

double GrainContactModule::stable_dt_s(const core::SimulationState&) const {
  if (awake_.empty() || v_rel_max_ <= 0.0) return kInf;
  return kStepTravel * spacing_m_ / v_rel_max_;
}

void GrainContactModule::measure_relative_speed(const core::SimulationState& s) {
  // Over the candidate pairs of the last search: a body in flight near nothing does not hold
  // the thermal step (its contacts, when it reaches something, are resolved by the sub-steps).
  const auto& p = s.particles;
  double v2 = 0.0;
  for (const auto& c : pairs_) {
    const double dx = p.vx_m_per_s[c.i] - p.vx_m_per_s[c.j], dy = p.vy_m_per_s[c.i] - p.vy_m_per_s[c.j],
                 dz = p.vz_m_per_s[c.i] - p.vz_m_per_s[c.j];
    v2 = std::max(v2, dx * dx + dy * dy + dz * dz);
  }
  v_rel_max_ = std::sqrt(v2);
}

void GrainContactModule::prepare(core::SimulationState& s) {
  apply_regroups(s);
  wake(s);
  melt_force_.assign(bodies_.size(), Vector3d::Zero());
  melt_torque_.assign(bodies_.size(), Vector3d::Zero());
  step_travel_m_ = 0.0;
  resting_grid_valid_ = false;
  if (awake_.empty()) return;
  max_awake_ = std::max(max_awake_, awake_.size());
  find_contacts(s);
  contact_loads(s, 0.0);   // at the step's start: new pairs, bodies
}

double GrainContactModule::integrate(core::SimulationState& s, double span_s) {
  double t = 0.0, travel = 0.0;
  while (t < span_s) {
    if (since_search_m_ > 0.125 * skin_m_) find_contacts(s);
    const double left = span_s - t;
    double dt = std::min(next_dt_s_, left);
    if (left > dt && left < 2.0 * dt) dt = 0.5 * left;   // no sliver of a last sub-step
    const double v_before = v_max_;
    sub_step(s, dt);
    const double d = std::max(v_before, v_max_) * dt;
    travel += d;
    since_search_m_ += d;
    t = dt == left ? span_s : t + dt;
  }
  step_travel_m_ += travel;
  return travel;
}

void GrainContactModule::begin_flow(core::SimulationState& s) {
  prepare(s);
  flow_began_ = true;
}

double GrainContactModule::advance_with_flow(core::SimulationState& s, FlowRegion& region, double dt_s) {
  if (awake_.empty()) return 0.0;
  auto& blk = region.block;
  auto& p = s.particles;
  for (std::int32_t id : awake_) {
    melt_force_[static_cast<std::size_t>(id)].setZero();
    melt_torque_[static_cast<std::size_t>(id)].setZero();
  }
  // The melt's push on each moving body at the sub-step's start: the SPH force on its wall rows.
  for (std::size_t w = blk.n_fluid; w < blk.n; ++w) {
    const std::uint32_t g = region.global[w];
    const std::int32_t id = p.grain_id[g];
    if (id < 0 || !moving_[static_cast<std::size_t>(id)]) continue;
    const auto& b = bodies_[static_cast<std::size_t>(id)];
    const Vector3d f = blk.mass[w] * Vector3d(blk.ax[w], blk.ay[w], blk.az[w]);
    const Vector3d r(s.box.wrap(0, p.x_m[g] - b.x.x()), s.box.wrap(1, p.y_m[g] - b.x.y()), p.z_m[g] - b.x.z());
    melt_force_[static_cast<std::size_t>(id)] += f;
    melt_torque_[static_cast<std::size_t>(id)] += r.cross(f);
  }
  const double travel = integrate(s, dt_s);
  for (std::size_t w = blk.n_fluid; w < blk.n; ++w) {
    const std::uint32_t g = region.global[w];
    const std::int32_t id = p.grain_id[g];
    if (id >= 0 && moving_[static_cast<std::size_t>(id)]) load_kinematics(p, g, blk, w);
  }
  return travel;
}

bool GrainContactModule::park_departed(core::SimulationState& s) {
  auto& p = s.particles;
  const auto reach = s.footprint.grown(kKernelSupport * h_m_);
  bool any = false;
  for (std::int32_t id : awake_) {
    auto& b = bodies_[static_cast<std::size_t>(id)];
    if (std::any_of(b.particles.begin(), b.particles.end(),
                    [&](std::uint32_t i) { return reach.contains(p.x_m[i], p.y_m[i], p.z_m[i]); }))
      continue;
    for (std::uint32_t i : b.particles) {
      p.grain_id[i] = core::kDepartedGrain;
      p.vx_m_per_s[i] = p.vy_m_per_s[i] = p.vz_m_per_s[i] = 0.0;
      p.fx_N[i] = p.fy_N[i] = p.fz_N[i] = 0.0;
    }
    ++departed_bodies_;
    departed_particles_ += b.particles.size();
    b.particles.clear();
    b.offset_body.clear();
    b.awake = false;
    moving_[static_cast<std::size_t>(id)] = 0;
    any = true;
  }
  if (any)
    awake_.erase(std::remove_if(awake_.begin(), awake_.end(),
                                [&](std::int32_t id) { return bodies_[static_cast<std::size_t>(id)].particles.empty(); }),
                 awake_.end());
  return any;
}

void GrainContactModule::after_update(core::SimulationState& s) {
  if (!flow_began_) {   // no melt this step: the bodies move over the whole step by themselves
    prepare(s);
    if (!awake_.empty()) integrate(s, s.dt_s);
  }
  flow_began_ = false;
  const bool parked = park_departed(s);
  if (awake_.empty()) {
    v_max_ = v_rel_max_ = 0.0;
    if (parked) ++s.geometry_version;
    return;
  }
  if (since_search_m_ > 0.0 || parked) find_contacts(s);   // the candidates where the bodies are now
  measure_relative_speed(s);
  ++thermal_steps_with_motion_;
  ++s.geometry_version;
  max_step_travel_rel_ = std::max(max_step_travel_rel_, step_travel_m_ / spacing_m_);
  // Quiet bodies resting on a solid out of the melt's reach fall asleep (at rest where they are;
  // one in free flight keeps its momentum, however slow).
  for (std::int32_t id : awake_) {
    auto& b = bodies_[static_cast<std::size_t>(id)];
    const auto k = static_cast<std::size_t>(id);
    const double speed = b.v.norm() + b.omega().norm() * b.radius_m;
    b.quiet_steps = speed < kSleepSpeed_m_per_s && resting_[k] && !touched_[k] ? b.quiet_steps + 1 : 0;
    if (b.quiet_steps >= kSleepSteps) {
      b.awake = false;
      b.v.setZero();
      b.L.setZero();
      place_particles(s, b);
    }
  }
}

nlohmann::json GrainContactModule::report() const {
  std::size_t bodies = 0;
  for (const auto& b : bodies_) bodies += !b.particles.empty();
  return {{"bodies", bodies},
          {"sub_steps", sub_steps_},
          {"thermal_steps_with_motion", thermal_steps_with_motion_},
          {"max_awake_bodies", max_awake_},
          {"max_candidate_pairs", max_pairs_},
          {"contact_searches", contact_searches_},
          {"contact_searches_beyond_the_list", fresh_searches_},
          {"max_step_travel_rel", max_step_travel_rel_},
          {"final_v_rel_max_m_per_s", v_rel_max_},
          {"body_rebuilds", rebuilt_bodies_},
          {"departed_bodies", departed_bodies_},
          {"departed_particles", departed_particles_},
          {"max_overlap_rel", max_overlap_rel_},
          {"max_speed_m_per_s", max_speed_m_per_s_},
          {"sub_step_min_s", dt_min_s_},
          {"stiffness_N_per_m", stiffness_N_per_m_},
          {"damping_ratio", law_.damping_ratio},
          {"friction", law_.friction}};
}

std::unique_ptr<core::Module> make_grain_contact(core::SimulationState& s) {
  return std::make_unique<GrainContactModule>(s);
}

core::ModuleSpec grain_contact_module() {
  core::ModuleSpec m{"grain_contact",
                     "rigid grains moved by the melt, spring-dashpot contacts between their particles",
                     {core::Field::velocity, core::Field::force},
                     {"melt_flow"},
                     true,
                     "",
                     true,
                     &make_grain_contact};
  return m;
}

}  // namespace lpbf::sph
