#include "solver/dem/world.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::dem {

namespace {

using Idx = std::int64_t;


// Unit quaternion of the rotation vector theta. A grain turns by ~1e-5 rad per step, so the
// series (error ~|theta|^6 / 46080 < 1e-17 below 1e-2 rad) replaces sin, cos and sqrt.
Eigen::Quaterniond rotation_quaternion(const Eigen::Vector3d& theta) {
  const double t2 = theta.squaredNorm();
  if (t2 < 1e-4) {
    const double c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
    const double s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;  // sin(|t|/2) / |t|
    return Eigen::Quaterniond(c, s * theta.x(), s * theta.y(), s * theta.z());
  }
  const double angle = std::sqrt(t2);
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, theta / angle));
}

Eigen::Vector3d angular_velocity(const Eigen::Matrix3d& R, const Eigen::Vector3d& I, const Eigen::Vector3d& L) {
  return R * (R.transpose() * L).cwiseQuotient(I);
}

// Cell indices along one axis that neighbour cell c (c - 1, c, c + 1), each once.
// Runs f(i) for i in [0, n), with OpenMP only when asked: even a disabled (if(false))
// parallel region costs futex calls in libgomp, which dominate small systems.
template <class F>
void for_each_index(Idx n, bool parallel, F&& f) {
  if (parallel) {
#pragma omp parallel for schedule(static)
    for (Idx i = 0; i < n; ++i) f(i);
  } else {
    for (Idx i = 0; i < n; ++i) f(i);
  }
}

int neighbour_cells(int c, int n, bool periodic, int out[3]) {
  int k = 0;
  for (int d = -1; d <= 1; ++d) {
    int cc = c + d;
    if (periodic) {
      cc = ((cc % n) + n) % n;
    } else if (cc < 0 || cc >= n) {
      continue;
    }
    bool seen = false;
    for (int e = 0; e < k; ++e) seen |= out[e] == cc;
    if (!seen) out[k++] = cc;
  }
  return k;
}

}  // namespace

World::World(const Domain& domain, const ContactLaw& law, double density_kg_per_m3)
    : domain_(domain), law_(law), density_(density_kg_per_m3) {
  if (!(domain.x.length() > 0) || !(domain.y.length() > 0))
    throw Error(fmt::format("DEM domain: x [{}, {}] and y [{}, {}] must have positive extent", domain.x.lo,
                            domain.x.hi, domain.y.lo, domain.y.hi));
  if (!(law.stiffness_N_per_m > 0)) throw Error("DEM: contact stiffness must be > 0");
  if (!(density_kg_per_m3 > 0)) throw Error("DEM: grain density must be > 0");
}

std::size_t World::add(const GrainInit& g) {
  const auto& s = g.shape;
  if (!(s.a > 0 && s.b > 0 && s.c > 0 && s.m >= 2.0))
    throw Error(fmt::format("DEM: grain {} has semi-axes ({}, {}, {}) and m = {}; expected positive axes, m >= 2",
                            g.id, s.a, s.b, s.c, s.m));
  x.push_back(g.center);
  v.push_back(g.velocity);
  q.push_back(g.orientation.normalized());
  shape.push_back(s);
  mass.push_back(density_ * volume(s));
  inertia.push_back(principal_inertia(s, density_));
  r_bound.push_back(bounding_radius(s));
  r_eq.push_back(equivalent_radius(s));
  id.push_back(g.id);
  const Eigen::Matrix3d R = q.back().toRotationMatrix();
  L.push_back(R * inertia.back().cwiseProduct(R.transpose() * g.angular_velocity));
  omega.push_back(g.angular_velocity);
  force.push_back(Eigen::Vector3d::Zero());
  torque.push_back(Eigen::Vector3d::Zero());
  walls_.push_back({});
  wrap(x.back());
  list_valid_ = forces_valid_ = false;
  return x.size() - 1;
}

void World::remove_if(const std::function<bool(std::size_t)>& drop) {
  std::vector<std::int32_t> map(size(), -1);
  std::size_t n = 0;
  for (std::size_t i = 0; i < size(); ++i) {
    if (drop(i)) continue;
    map[i] = static_cast<std::int32_t>(n);
    if (n != i) {
      x[n] = x[i], v[n] = v[i], L[n] = L[i], omega[n] = omega[i], q[n] = q[i];
      shape[n] = shape[i], mass[n] = mass[i], r_bound[n] = r_bound[i], r_eq[n] = r_eq[i];
      inertia[n] = inertia[i], id[n] = id[i], force[n] = force[i], torque[n] = torque[i];
      walls_[n] = walls_[i];
    }
    ++n;
  }
  for (auto* vec : {&x, &v, &L, &omega, &force, &torque, &inertia}) vec->resize(n);
  q.resize(n), shape.resize(n), mass.resize(n), r_bound.resize(n), r_eq.resize(n), id.resize(n), walls_.resize(n);
  // The map is monotone, so the surviving pairs stay sorted by (i, j).
  std::size_t m = 0;
  for (auto& ps : pairs_) {
    if (map[ps.i] < 0 || map[ps.j] < 0) continue;
    ps.i = map[ps.i], ps.j = map[ps.j];
    pairs_[m++] = ps;
  }
  pairs_.resize(m);
  list_valid_ = forces_valid_ = false;
}

bool World::parallel() const { return size() >= parallel_min_grains_; }

double World::stable_time_step(double steps_per_contact) const {
  if (mass.empty()) return 0;
  const double m_min = *std::min_element(mass.begin(), mass.end());
  return contact_time(law_.stiffness_N_per_m, 0.5 * m_min, law_.damping_ratio) / steps_per_contact;
}

Eigen::Vector3d World::min_image(Eigen::Vector3d d) const {
  if (domain_.x.periodic) d.x() -= domain_.x.length() * std::nearbyint(d.x() / domain_.x.length());
  if (domain_.y.periodic) d.y() -= domain_.y.length() * std::nearbyint(d.y() / domain_.y.length());
  return d;
}

void World::wrap(Eigen::Vector3d& p) const {
  if (domain_.x.periodic) {
    const double Lx = domain_.x.length();
    p.x() -= Lx * std::floor((p.x() - domain_.x.lo) / Lx);
  }
  if (domain_.y.periodic) {
    const double Ly = domain_.y.length();
    p.y() -= Ly * std::floor((p.y() - domain_.y.lo) / Ly);
  }
}

bool World::needs_rebuild() const {
  const double lim2 = 0.25 * skin_ * skin_;
  const Idx n = static_cast<Idx>(size());
  for (Idx i = 0; i < n; ++i)  // a few ns per grain: not worth a thread team
    if (min_image(x[i] - x_at_build_[i]).squaredNorm() > lim2) return true;
  return false;
}

void World::rebuild_neighbors() {
  ++rebuilds_;
  const std::size_t n = size();
  double rb_max = 0, req_max = 0, zmin = HUGE_VAL, zmax = -HUGE_VAL;
  for (std::size_t i = 0; i < n; ++i) {
    rb_max = std::max(rb_max, r_bound[i]);
    req_max = std::max(req_max, r_eq[i]);
    zmin = std::min(zmin, x[i].z());
    zmax = std::max(zmax, x[i].z());
  }
  // Skin: 20 % of a grain radius. Rebuilds then come every few hundred steps at deposition
  // speeds, while the list stays within a few bounding-sphere neighbours per grain.
  skin_ = 0.2 * req_max;
  const double cut = 2 * rb_max + skin_;
  const Axis* axes[2] = {&domain_.x, &domain_.y};
  int nc[3];
  double cs[3], lo[3];
  for (int k = 0; k < 2; ++k) {
    const double len = axes[k]->length();
    if (axes[k]->periodic && len < 2 * cut)
      throw Error(fmt::format("DEM: the periodic {} extent {:.3g} m is below two interaction ranges ({:.3g} m); "
                              "enlarge the tile or use smaller grains",
                              k == 0 ? "x" : "y", len, 2 * cut));
    nc[k] = std::max(1, static_cast<int>(std::floor(len / cut)));
    cs[k] = len / nc[k];
    lo[k] = axes[k]->lo;
  }
  if (n == 0) zmin = zmax = 0;
  nc[2] = std::max(1, static_cast<int>(std::floor((zmax - zmin) / cut)) + 1);
  cs[2] = cut;
  lo[2] = zmin;
  const bool per[3] = {domain_.x.periodic, domain_.y.periodic, false};
  auto cell_of = [&](const Eigen::Vector3d& p, int k) {
    return std::clamp(static_cast<int>(std::floor((p[k] - lo[k]) / cs[k])), 0, nc[k] - 1);
  };
  const std::size_t ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
  std::vector<std::int32_t> start(ncell + 1, 0), list(n), cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = (cell_of(x[i], 2) * nc[1] + cell_of(x[i], 1)) * nc[0] + cell_of(x[i], 0);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) list[fill[cell[i]]++] = static_cast<std::int32_t>(i);
  }

  std::vector<PairState> fresh;
  std::vector<std::int32_t> js;
  for (std::size_t i = 0; i < n; ++i) {
    const int ci[3] = {cell_of(x[i], 0), cell_of(x[i], 1), cell_of(x[i], 2)};
    int nb[3][3], cnt[3];
    for (int k = 0; k < 3; ++k) cnt[k] = neighbour_cells(ci[k], nc[k], per[k], nb[k]);
    js.clear();
    for (int a = 0; a < cnt[2]; ++a)
      for (int b = 0; b < cnt[1]; ++b)
        for (int c = 0; c < cnt[0]; ++c) {
          const std::size_t cc = (static_cast<std::size_t>(nb[2][a]) * nc[1] + nb[1][b]) * nc[0] + nb[0][c];
          for (std::int32_t e = start[cc]; e < start[cc + 1]; ++e) {
            const std::int32_t j = list[e];
            if (j <= static_cast<std::int32_t>(i)) continue;
            const double reach = r_bound[i] + r_bound[j] + skin_;
            if (min_image(x[j] - x[i]).squaredNorm() < reach * reach) js.push_back(j);
          }
        }
    std::sort(js.begin(), js.end());
    for (auto j : js) {
      PairState ps;
      ps.i = static_cast<std::int32_t>(i);
      ps.j = j;
      fresh.push_back(ps);
    }
  }
  // Carry contact histories over (both lists are sorted by (i, j)).
  std::size_t o = 0;
  for (auto& ps : fresh) {
    while (o < pairs_.size() && (pairs_[o].i < ps.i || (pairs_[o].i == ps.i && pairs_[o].j < ps.j))) ++o;
    if (o < pairs_.size() && pairs_[o].i == ps.i && pairs_[o].j == ps.j) ps = pairs_[o];
  }
  pairs_.swap(fresh);
  pair_out_.assign(pairs_.size(), {});

  involve_start_.assign(n + 1, 0);
  for (const auto& ps : pairs_) ++involve_start_[ps.i + 1], ++involve_start_[ps.j + 1];
  for (std::size_t i = 0; i < n; ++i) involve_start_[i + 1] += involve_start_[i];
  involve_.resize(2 * pairs_.size());
  std::vector<std::int32_t> fill(involve_start_.begin(), involve_start_.end() - 1);
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    involve_[fill[pairs_[p].i]++] = static_cast<std::int32_t>(p + 1);
    involve_[fill[pairs_[p].j]++] = -static_cast<std::int32_t>(p + 1);
  }
  x_at_build_ = x;
  list_valid_ = true;
}

bool World::still_apart(const PairState& ps, const Eigen::Vector3d& d) const {
  if (ps.apart.gap <= 0) return false;
  // chord swept at radius r by a rotation through theta: 2 sin(theta/2) r, and
  // sin(theta/2) = sqrt(1 - (q . q0)^2) for unit quaternions
  auto chord = [](const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
    const double c = a.coeffs().dot(b.coeffs());
    return 2 * std::sqrt(std::max(0.0, 1 - c * c));
  };
  const double moved = (d - ps.apart.d0).norm() + chord(q[ps.i], ps.apart.qi0) * r_bound[ps.i] +
                       chord(q[ps.j], ps.apart.qj0) * r_bound[ps.j];
  return moved < ps.apart.gap;
}

void World::pair_force(PairState& ps, PairOut& out, NarrowStats& st, double& max_rel) {
  const std::size_t i = ps.i, j = ps.j;
  out.touching = false;
  const Eigen::Vector3d d = min_image(x[j] - x[i]);
  const double reach = r_bound[i] + r_bound[j];
  ContactPoint cp;
  bool hit = false;
  if (d.squaredNorm() < reach * reach) {
    const Pose A{x[i], R_[i]}, B{x[i] + d, R_[j]};
    const auto& si = shape[i];
    const auto& sj = shape[j];
    const bool spheres = si.m == 2.0 && sj.m == 2.0 && si.a == si.b && si.a == si.c && sj.a == sj.b && sj.a == sj.c;
    if (spheres) {
      ++st.iterations;  // one closed-form evaluation
      hit = sphere_sphere(A.c, si.a, B.c, sj.a, cp);
    } else if (!still_apart(ps, d) && obb_overlap(si, A, sj, B)) {
      hit = superquadric_contact(si, A, sj, B, 0.5 * (r_eq[i] + r_eq[j]), ps.narrow, cp, st);
      if (!hit && ps.narrow.warm) ps.apart = {d, q[i], q[j], separation_lower_bound(ps.narrow.scale, si, sj)};
    }
    if (hit) {
      const Eigen::Vector3d ra = cp.point - A.c, rb = cp.point - B.c;
      const Eigen::Vector3d vrel = (v[j] + omega[j].cross(rb)) - (v[i] + omega[i].cross(ra));
      const double m_eff = mass[i] * mass[j] / (mass[i] + mass[j]);
      const double r_eff = r_eq[i] * r_eq[j] / (r_eq[i] + r_eq[j]);
      const ContactLoad load = contact_force(law_, cp, vrel, omega[j] - omega[i], m_eff, r_eff, dt_, ps.history);
      const Eigen::Vector3d& f = load.force;
      out.f_on_j = f;
      out.t_on_j = rb.cross(f) + load.torque;
      out.t_on_i = -ra.cross(f) - load.torque;
      out.touching = true;
      max_rel = std::max(max_rel, cp.overlap / std::min(r_eq[i], r_eq[j]));
    }
  }
  if (!hit) ps.history = {};
  if (hit) ps.apart.gap = -1;
}

void World::wall_forces(std::size_t i, NarrowStats&, double& max_rel, double& elastic) {
  const Pose A{x[i], R_[i]};
  auto& slots = walls_[i];
  bool used[kWallSlots] = {false, false, false, false};
  auto contact_with = [&](std::int32_t body, const ContactPoint& cp, const Eigen::Vector3d& body_velocity) {
    int slot = -1;
    for (int k = 0; k < kWallSlots; ++k)
      if (slots[k].body == body) slot = k;
    for (int k = 0; k < kWallSlots && slot < 0; ++k)
      if (slots[k].body < 0) slot = k, slots[k] = {body, {}};
    ContactHistory scratch;
    ContactHistory& h = slot >= 0 ? slots[slot].history : scratch;
    const Eigen::Vector3d r = cp.point - x[i];
    const Eigen::Vector3d vrel = (v[i] + omega[i].cross(r)) - body_velocity;
    const ContactLoad load = contact_force(law_, cp, vrel, omega[i], mass[i], r_eq[i], dt_, h);
    force[i] += load.force;
    torque[i] += r.cross(load.force) + load.torque;
    elastic += h.elastic_J;
    if (slot >= 0) used[slot] = true;
    max_rel = std::max(max_rel, cp.overlap / r_eq[i]);
  };
  ContactPoint cp;
  const double rb = r_bound[i];
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  if (x[i].z() - domain_.plate_z < rb &&
      plane_contact(shape[i], A, Eigen::Vector3d(0, 0, domain_.plate_z), Eigen::Vector3d::UnitZ(), cp))
    contact_with(0, cp, zero);
  const Axis* axes[2] = {&domain_.x, &domain_.y};
  for (int k = 0; k < 2; ++k) {
    if (axes[k]->periodic || axes[k]->open) continue;
    Eigen::Vector3d nrm = Eigen::Vector3d::Zero(), p0 = Eigen::Vector3d::Zero();
    nrm[k] = 1;
    p0[k] = axes[k]->lo;
    if (x[i][k] - axes[k]->lo < rb && plane_contact(shape[i], A, p0, nrm, cp)) contact_with(1 + 2 * k, cp, zero);
    p0[k] = axes[k]->hi;
    if (axes[k]->hi - x[i][k] < rb && plane_contact(shape[i], A, p0, -nrm, cp)) contact_with(2 + 2 * k, cp, zero);
  }
  // Boxes and, across periodic sides, their images one period away (a box spanning the whole
  // period along an axis is continuous there already: no image, or the seam would count twice).
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const Eigen::Vector3d ext = boxes[b].hi - boxes[b].lo;
    const int nx = domain_.x.periodic && ext.x() < domain_.x.length() ? 1 : 0;
    const int ny = domain_.y.periodic && ext.y() < domain_.y.length() ? 1 : 0;
    for (int sx = -nx; sx <= nx; ++sx)
      for (int sy = -ny; sy <= ny; ++sy) {
        const Eigen::Vector3d shift(sx * domain_.x.length(), sy * domain_.y.length(), 0);
        const Eigen::Vector3d lo = boxes[b].lo + shift, hi = boxes[b].hi + shift;
        const Eigen::Vector3d gap = x[i].cwiseMax(lo).cwiseMin(hi) - x[i];
        if (gap.squaredNorm() < rb * rb && box_contact(shape[i], A, lo, hi, cp))
          contact_with(static_cast<std::int32_t>(5 + b), cp, boxes[b].velocity);
      }
  }
  for (int k = 0; k < kWallSlots; ++k)
    if (!used[k]) slots[k] = {};
}

void World::compute_forces() {
  const Idx n = static_cast<Idx>(size());
  R_.resize(size());
  for_each_index(n, parallel(), [&](Idx i) {
    R_[i] = q[i].toRotationMatrix();
    omega[i] = angular_velocity(R_[i], inertia[i], L[i]);
  });
  if (!list_valid_ || needs_rebuild()) rebuild_neighbors();
  const Idx np = static_cast<Idx>(pairs_.size());
  double max_rel = 0, wall_elastic = 0;
  std::uint64_t evals = 0;
  struct Tally {
    NarrowStats st;
    double max_rel = 0, elastic = 0;
  };
  auto one_grain = [&](Idx i, Tally& t) {
    force[i] = mass[i] * domain_.gravity;
    torque[i].setZero();
    wall_forces(static_cast<std::size_t>(i), t.st, t.max_rel, t.elastic);
  };
  auto merge = [&](const Tally& t) {
    narrow_.calls += t.st.calls;
    narrow_.iterations += t.st.iterations;
    narrow_.fallbacks += t.st.fallbacks;
    evals += t.st.calls;
    max_rel = std::max(max_rel, t.max_rel);
    wall_elastic += t.elastic;
  };
  if (parallel()) {
#pragma omp parallel
    {
      Tally t;
#pragma omp for schedule(dynamic, 64) nowait
      for (Idx p = 0; p < np; ++p) pair_force(pairs_[p], pair_out_[p], t.st, t.max_rel);
#pragma omp for schedule(static)
      for (Idx i = 0; i < n; ++i) one_grain(i, t);
#pragma omp critical(dem_stats)
      merge(t);
    }
  } else {
    Tally t;
    for (Idx p = 0; p < np; ++p) pair_force(pairs_[p], pair_out_[p], t.st, t.max_rel);
    for (Idx i = 0; i < n; ++i) one_grain(i, t);
    merge(t);
  }
  // Pair forces summed per grain in pair order: the same bits for any thread count.
  for_each_index(n, parallel(), [&](Idx i) {
    for (std::int32_t e = involve_start_[i]; e < involve_start_[i + 1]; ++e) {
      const std::int32_t ref = involve_[e];
      const PairOut& po = pair_out_[std::abs(ref) - 1];
      if (!po.touching) continue;
      if (ref > 0) {
        force[i] -= po.f_on_j;
        torque[i] += po.t_on_i;
      } else {
        force[i] += po.f_on_j;
        torque[i] += po.t_on_j;
      }
    }
  });
  double pair_elastic = 0;
  for (const auto& ps : pairs_) pair_elastic += ps.history.elastic_J;
  elastic_J_ = pair_elastic + wall_elastic;
  max_overlap_rel_ = max_rel;
  contact_evals_ += evals;
  forces_valid_ = true;
}

void World::evaluate_contacts() {
  if (!(dt_ > 0)) dt_ = 1e-12;  // tangential springs are only loaded by v dt: keep them ~0
  compute_forces();
}

void World::step(int nsteps) {
  if (!(dt_ > 0)) throw Error("DEM: time step not set");
  if (!forces_valid_) compute_forces();
  const Idx n = static_cast<Idx>(size());
  for (int s = 0; s < nsteps; ++s) {
    for_each_index(n, parallel(), [&](Idx i) {
      v[i] += (0.5 * dt_ / mass[i]) * force[i];
      L[i] += 0.5 * dt_ * torque[i];
      x[i] += dt_ * v[i];
      wrap(x[i]);
      // Rotation over dt at the midpoint angular velocity (second order for free rotation).
      const Eigen::Vector3d w0 = angular_velocity(q[i].toRotationMatrix(), inertia[i], L[i]);
      const Eigen::Quaterniond q_half = rotation_quaternion(0.5 * dt_ * w0) * q[i];
      const Eigen::Vector3d w_half = angular_velocity(q_half.toRotationMatrix(), inertia[i], L[i]);
      q[i] = (rotation_quaternion(dt_ * w_half) * q[i]).normalized();
    });
    for (auto& b : boxes) {
      b.lo += dt_ * b.velocity;
      b.hi += dt_ * b.velocity;
    }
    time_ += dt_;
    compute_forces();
    for_each_index(n, parallel(), [&](Idx i) {
      v[i] += (0.5 * dt_ / mass[i]) * force[i];
      L[i] += 0.5 * dt_ * torque[i];
      omega[i] = angular_velocity(R_[i], inertia[i], L[i]);
    });
  }
}

double World::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < size(); ++i) e += 0.5 * mass[i] * v[i].squaredNorm() + 0.5 * omega[i].dot(L[i]);
  return e;
}

double World::potential_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < size(); ++i) e -= mass[i] * domain_.gravity.dot(x[i] - Eigen::Vector3d(0, 0, domain_.plate_z));
  return e;
}

io::Bed World::to_bed() const {
  io::Bed b;
  for (std::size_t i = 0; i < size(); ++i) {
    b.center_m.push_back({x[i].x(), x[i].y(), x[i].z() - domain_.plate_z});
    b.orientation.push_back({q[i].w(), q[i].x(), q[i].y(), q[i].z()});
    b.semi_axes_m.push_back({shape[i].a, shape[i].b, shape[i].c});
    b.shape_m.push_back(shape[i].m);
    b.id.push_back(id[i]);
  }
  b.domain_size_m = {domain_.x.length(), domain_.y.length()};
  b.periodic_sides = domain_.x.periodic && domain_.y.periodic;
  b.density_kg_per_m3 = density_;
  b.max_overlap_rel = max_overlap_rel_;
  return b;
}

}  // namespace lpbf::dem
