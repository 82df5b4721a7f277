#include "solver/sph/flow_pairs.hpp"

#include <algorithm>
#include <cmath>

#include "solver/base/parallel.hpp"
#include "solver/core/particles.hpp"
#include "solver/sph/wcsph.hpp"

namespace lpbf::sph {

namespace {
// |a - b|^2 by the minimum image, in the order the cell-list search takes it (the same pair at
// the same positions gets the same verdict from both).
inline double dist2(const neighbors::Box& box, double ax, double ay, double az, double bx, double by, double bz) {
  const double dx = box.wrap(0, ax - bx), dy = box.wrap(1, ay - by), dz = az - bz;
  return dx * dx + dy * dy + dz * dz;
}
inline bool is_solid(std::int32_t grain) { return grain != core::kLiquidGrain && grain != core::kDepartedGrain; }
}  // namespace

void RegionRebuild::build(const RegionSource& p, const neighbors::Box& box, const std::vector<std::uint32_t>& fluid,
                          double R, RegionRows out) {
  const double R2 = R * R;
  if (mark_.size() != p.n) mark_.assign(p.n, 0);
  grid_.build({p.x, p.y, p.z, p.n}, R, box);
  std::vector<std::uint32_t> walls;
  for (std::uint32_t a : fluid) {
    grid_.for_each_candidate(p.x[a], p.y[a], p.z[a], [&](std::uint32_t j) {
      if (mark_[j] || !is_solid(p.grain[j])) return;
      if (dist2(box, p.x[a], p.y[a], p.z[a], p.x[j], p.y[j], p.z[j]) >= R2) return;
      mark_[j] = 1;
      walls.push_back(j);
    });
  }
  std::sort(walls.begin(), walls.end());
  for (std::uint32_t w : walls) mark_[w] = 0;
  out.global = fluid;
  out.global.insert(out.global.end(), walls.begin(), walls.end());
  out.n_fluid = fluid.size();
  const std::size_t n = out.global.size();
  x_.resize(n);
  y_.resize(n);
  z_.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint32_t g = out.global[r];
    x_[r] = p.x[g];
    y_[r] = p.y[g];
    z_[r] = p.z[g];
  }
  build_flow_pairs({x_.data(), y_.data(), z_.data(), n}, out.n_fluid, box, R, block_grid_, out.pairs);
}

void RegionUpdates::Grid::build(const RegionSource& p, double cell_m, const neighbors::Box& b) {
  index.set(b, cell_m, kReach);
  cells.resize(index.cells());
  for (auto& c : cells) c.clear();
  cell_of.resize(p.n);
  for (std::size_t i = 0; i < p.n; ++i) {
    const auto c = static_cast<std::uint32_t>(index.cell(p.x[i], p.y[i], p.z[i]));
    cells[c].push_back(static_cast<std::uint32_t>(i));
    cell_of[i] = c;
  }
}

void RegionUpdates::Grid::move(std::uint32_t i, double x, double y, double z) {
  const auto c = static_cast<std::uint32_t>(index.cell(x, y, z));
  if (c == cell_of[i]) return;
  auto& from = cells[cell_of[i]];
  *std::find(from.begin(), from.end(), i) = from.back();
  from.pop_back();
  cells[c].push_back(i);
  cell_of[i] = c;
}

bool RegionUpdates::fits(const neighbors::Box& box, double radius_m, double skin_m) {
  const double cell = (radius_m + 1.5 * skin_m) / kReach;
  for (int a = 0; a < 3; ++a)
    if (box.periodic[a] && std::floor(box.length(a) / cell) < 2 * kReach + 1) return false;
  return true;
}

void RegionUpdates::fresh_start(const RegionSource& p, const neighbors::Box& box) {
  slot_of_.assign(p.n, kNone);
  free_.clear();
  for (std::size_t s = particle_.size(); s-- > 0;) {
    particle_[s] = kNone;
    rows_[s].clear();
    free_.push_back(static_cast<std::uint32_t>(s));
  }
  members_ = 0;
  grid_.build(p, cell_m(), box);
  solid_drift_m_ = 0.0;
  ready_ = true;
  ++fresh_builds_;
}

std::uint32_t RegionUpdates::add_member(std::uint32_t g, bool fluid, const RegionSource& p) {
  std::uint32_t s;
  if (!free_.empty()) {
    s = free_.back();
    free_.pop_back();
  } else {
    s = static_cast<std::uint32_t>(particle_.size());
    particle_.push_back(kNone);
    for (auto* v : {&fluid_, &state_, &mark_}) v->push_back(0);
    for (auto* v : {&x0_, &y0_, &z0_, &xc_, &yc_, &zc_}) v->push_back(0.0);
    rows_.emplace_back();
  }
  particle_[s] = g;
  fluid_[s] = fluid;
  state_[s] = kSearched;
  x0_[s] = xc_[s] = p.x[g];
  y0_[s] = yc_[s] = p.y[g];
  z0_[s] = zc_[s] = p.z[g];
  rows_[s].clear();
  slot_of_[g] = s;
  grid_.move(g, p.x[g], p.y[g], p.z[g]);
  ++members_;
  return s;
}

void RegionUpdates::erase_from(std::uint32_t row, std::uint32_t s) {
  auto& r = rows_[row];
  r.erase(std::find(r.begin(), r.end(), s));
}

void RegionUpdates::remove_member(std::uint32_t s) {
  for (std::uint32_t c : rows_[s]) {
    erase_from(c, s);
    drop_.push_back(c);
  }
  rows_[s].clear();
  slot_of_[particle_[s]] = kNone;
  particle_[s] = kNone;
  free_.push_back(s);
  --members_;
}

void RegionUpdates::search(const RegionSource& p, const neighbors::Box& box, const std::vector<std::uint32_t>& ids) {
  const double Ri = radius_ + skin_, Ri2 = Ri * Ri;
  // A fluid row lists every member within reach and meets the solids outside the list; a wall
  // row lists fluid members only.
  const std::size_t n = ids.size();
#pragma omp parallel for schedule(dynamic, 16) if (n >= 256)
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t s = ids[k];
    auto& row = rows_[s];
    row.clear();
    const double qx = x0_[s], qy = y0_[s], qz = z0_[s];
    const bool fluid_row = fluid_[s];
    grid_.index.for_each_cell(qx, qy, qz, kReach, [&](std::size_t cell) {
      for (const std::uint32_t j : grid_.cells[cell]) {
        const std::uint32_t c = slot_of_[j];
        if (c != kNone) {
          if (c == s || (!fluid_row && !fluid_[c])) continue;
          if (dist2(box, qx, qy, qz, x0_[c], y0_[c], z0_[c]) < Ri2) row.push_back(c);
        } else if (fluid_row && is_solid(p.grain[j]) && dist2(box, qx, qy, qz, p.x[j], p.y[j], p.z[j]) < Ri2) {
          row.push_back(j | kOutside);
        }
      }
    });
  }
}

void RegionUpdates::update(const RegionSource& p, const neighbors::Box& box, const std::vector<std::uint32_t>& fluid,
                           RegionRows out, const std::vector<std::uint32_t>* moved_solids) {
  ++updates_;
  const double half_skin2 = 0.25 * skin_ * skin_;
  {
    // Solids outside the list may have come into reach by more than the list's margin: afresh.
    // (However many rows are to be searched, patching them costs less than a fresh build: both
    // search those rows, the fresh build also rebins every particle.)
    if (moved_solids) solid_drift_m_ = 0.0;   // each moved solid is probed below
    const bool drifted = ready_ && 2.0 * solid_drift_m_ > skin_;
    drift_fresh_builds_ += drifted;
    if (!ready_ || slot_of_.size() != p.n || drifted) fresh_start(p, box);
    searched_.clear();
    touched_.clear();
    drop_.clear();
    frozen_.clear();
    // Membership: departed particles leave the list; a particle that melted is searched again
    // (it gains its wall neighbours), one that froze keeps its fluid neighbours only.
    for (std::uint32_t s = 0; s < particle_.size(); ++s) {
      const std::uint32_t g = particle_[s];
      if (g == kNone) continue;
      const std::int32_t grain = p.grain[g];
      if (grain == core::kDepartedGrain) {
        remove_member(s);
        continue;
      }
      const bool f = grain == core::kLiquidGrain;
      if (f == static_cast<bool>(fluid_[s])) continue;
      fluid_[s] = f;
      if (f) {
        state_[s] = kSearched;
        searched_.push_back(s);
      } else {
        frozen_.push_back(s);
      }
    }
    for (const std::uint32_t s : frozen_) {
      auto& r = rows_[s];
      std::size_t m = 0;
      for (const std::uint32_t c : r) {
        if (fluid_[c]) {
          r[m++] = c;
        } else {
          erase_from(c, s);
          drop_.push_back(c);
        }
      }
      r.resize(m);
      drop_.push_back(s);
    }
    for (const std::uint32_t g : fluid)
      if (slot_of_[g] == kNone) searched_.push_back(add_member(g, true, p));
    // A solid outside the list that moved joins it as a wall searched afresh (it leaves again
    // below if no fluid reference is within reach).
    searched2_.clear();
    if (moved_solids)
      for (const std::uint32_t g : *moved_solids)
        if (slot_of_[g] == kNone && is_solid(p.grain[g])) searched2_.push_back(add_member(g, false, p));
    // Current positions (bins follow them); past skin / 2 of its reference a row is searched.
    for (std::uint32_t s = 0; s < particle_.size(); ++s) {
      const std::uint32_t g = particle_[s];
      if (g == kNone) continue;
      xc_[s] = p.x[g];
      yc_[s] = p.y[g];
      zc_[s] = p.z[g];
      grid_.move(g, xc_[s], yc_[s], zc_[s]);
      if (state_[s] == kKept && dist2(box, xc_[s], yc_[s], zc_[s], x0_[s], y0_[s], z0_[s]) > half_skin2) {
        state_[s] = kSearched;
        searched_.push_back(s);
      }
    }
  }
  // The searched rows take their references where they are; their old neighbours lose them.
  for (const std::uint32_t s : searched_) {
    x0_[s] = xc_[s];
    y0_[s] = yc_[s];
    z0_[s] = zc_[s];
    for (const std::uint32_t c : rows_[s])
      if (state_[c] == kKept) {
        state_[c] = kTouched;
        touched_.push_back(c);
      }
  }
  search(p, box, searched_);
  // Solids met for the first time join the list as walls, searched in turn (fluid members only).
  for (const std::uint32_t s : searched_)
    for (std::uint32_t& e : rows_[s]) {
      if (!(e & kOutside)) continue;
      const std::uint32_t g = e & ~kOutside;
      if (slot_of_[g] == kNone) searched2_.push_back(add_member(g, false, p));
      e = slot_of_[g];
    }
  search(p, box, searched2_);
  // Patch: touched rows drop their searched neighbours, searched rows take their fresh search,
  // every other row gains the mirror of it (the list stays symmetric).
  for (const std::uint32_t c : touched_) {
    auto& r = rows_[c];
    r.erase(std::remove_if(r.begin(), r.end(), [&](std::uint32_t q) { return state_[q] == kSearched; }), r.end());
    if (!fluid_[c]) drop_.push_back(c);
  }
  const auto mirror = [&](const std::vector<std::uint32_t>& ids, bool all) {
    for (const std::uint32_t s : ids) {
      for (const std::uint32_t c : rows_[s])
        if (all || state_[c] != kSearched) rows_[c].push_back(s);
      if (!fluid_[s]) drop_.push_back(s);
    }
  };
  mirror(searched_, false);
  mirror(searched2_, false);
  for (const std::uint32_t s : searched_) state_[s] = kKept;
  for (const std::uint32_t s : searched2_) state_[s] = kKept;
  for (const std::uint32_t c : touched_) state_[c] = kKept;
  // A wall left without fluid neighbours leaves the list where it sits at its reference; one that
  // moved since is searched at where it is now first (it may have come into someone's reach),
  // so that a solid outside the list is always where the list last looked.
  searched3_.clear();
  for (const std::uint32_t c : drop_) {
    if (particle_[c] == kNone || fluid_[c] || !rows_[c].empty() || state_[c] != kKept) continue;
    if (xc_[c] == x0_[c] && yc_[c] == y0_[c] && zc_[c] == z0_[c]) {
      remove_member(c);
    } else {
      state_[c] = kSearched;
      x0_[c] = xc_[c];
      y0_[c] = yc_[c];
      z0_[c] = zc_[c];
      searched3_.push_back(c);
    }
  }
  search(p, box, searched3_);
  mirror(searched3_, true);   // their rows were empty: no neighbour lists them
  for (const std::uint32_t s : searched3_) {
    state_[s] = kKept;
    if (rows_[s].empty()) remove_member(s);
  }
  last_searched_ = searched_.size() + searched2_.size() + searched3_.size();
  rows_searched_ += last_searched_;
  assemble(fluid, box, out);
}

void RegionUpdates::assemble(const std::vector<std::uint32_t>& fluid, const neighbors::Box& box, RegionRows out) {
  const std::size_t nf = fluid.size();
  const double R2 = radius_ * radius_;
  // Each fluid row's listed neighbours within `radius` at the current positions, in a scratch
  // CSR with room for the whole listed row; the walls met are marked.
  scratch_start_.resize(nf + 1);
  scratch_len_.resize(nf);
  scratch_start_[0] = 0;
  for (std::size_t k = 0; k < nf; ++k) scratch_start_[k + 1] = scratch_start_[k] + rows_[slot_of_[fluid[k]]].size();
  scratch_.resize(scratch_start_[nf]);
  std::uint8_t* mark = mark_.data();
#pragma omp parallel for schedule(dynamic, 256) if (nf >= kParallelMin / 16)
  for (std::size_t k = 0; k < nf; ++k) {
    const std::uint32_t s = slot_of_[fluid[k]];
    std::uint32_t* o = scratch_.data() + scratch_start_[k];
    std::size_t m = 0;
    for (const std::uint32_t c : rows_[s]) {
      if (dist2(box, xc_[s], yc_[s], zc_[s], xc_[c], yc_[c], zc_[c]) >= R2) continue;
      o[m++] = c;
      if (!fluid_[c]) {
#pragma omp atomic write
        mark[c] = 1;
      }
    }
    scratch_len_[k] = m;
  }
  walls_.clear();
  for (std::uint32_t s = 0; s < particle_.size(); ++s)
    if (mark_[s]) {
      mark_[s] = 0;
      walls_.push_back(s);
    }
  std::sort(walls_.begin(), walls_.end(), [&](std::uint32_t a, std::uint32_t b) { return particle_[a] < particle_[b]; });
  block_row_.resize(particle_.size());
  const std::size_t n = nf + walls_.size();
  out.global.resize(n);
  out.n_fluid = nf;
  for (std::size_t k = 0; k < nf; ++k) {
    block_row_[slot_of_[fluid[k]]] = static_cast<std::int32_t>(k);
    out.global[k] = fluid[k];
  }
  for (std::size_t i = 0; i < walls_.size(); ++i) {
    block_row_[walls_[i]] = static_cast<std::int32_t>(nf + i);
    out.global[nf + i] = particle_[walls_[i]];
  }
  // Wall rows: the mirror of the fluid rows' wall entries (ascending fluid row).
  auto& pl = out.pairs;
  pl.row_end.clear();
  pl.row_start.assign(n + 1, 0);
  for (std::size_t k = 0; k < nf; ++k) {
    pl.row_start[k + 1] = scratch_len_[k];
    const std::uint32_t* o = scratch_.data() + scratch_start_[k];
    for (std::size_t m = 0; m < scratch_len_[k]; ++m)
      if (!fluid_[o[m]]) ++pl.row_start[static_cast<std::size_t>(block_row_[o[m]]) + 1];
  }
  for (std::size_t r = 0; r < n; ++r) pl.row_start[r + 1] += pl.row_start[r];
  if (pl.col.capacity() < pl.row_start[n]) pl.col.reserve(pl.row_start[n] + pl.row_start[n] / 4);
  pl.col.resize(pl.row_start[n]);
  const std::int32_t* row = block_row_.data();
#pragma omp parallel for schedule(dynamic, 256) if (nf >= kParallelMin / 16)
  for (std::size_t k = 0; k < nf; ++k) {
    const std::uint32_t* o = scratch_.data() + scratch_start_[k];
    std::uint32_t* c = pl.col.data() + pl.row_start[k];
    for (std::size_t m = 0; m < scratch_len_[k]; ++m) c[m] = static_cast<std::uint32_t>(row[o[m]]);
  }
  std::vector<std::size_t>& fill = scratch_start_;   // reused: the wall rows' fill pointers
  fill.resize(walls_.size());
  for (std::size_t i = 0; i < walls_.size(); ++i) fill[i] = pl.row_start[nf + i];
  for (std::size_t k = 0; k < nf; ++k) {
    const std::uint32_t* c = pl.col.data() + pl.row_start[k];
    for (std::size_t m = 0; m < scratch_len_[k]; ++m)
      if (c[m] >= nf) pl.col[fill[c[m] - nf]++] = static_cast<std::uint32_t>(k);
  }
}

std::vector<RegionUpdates::Entry> RegionUpdates::list() const {
  std::vector<Entry> out;
  for (std::uint32_t s = 0; s < particle_.size(); ++s) {
    if (particle_[s] == kNone) continue;
    Entry e{particle_[s], static_cast<bool>(fluid_[s]), x0_[s], y0_[s], z0_[s], {}};
    for (const std::uint32_t c : rows_[s]) e.neighbours.push_back(particle_[c]);
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace lpbf::sph
