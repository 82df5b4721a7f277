#include "solver/sph/conduction.hpp"

#include "solver/core/kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace lpbf::sph {

namespace {
neighbors::Positions positions(const core::ParticleStore& p) {
  return {p.x_m.data(), p.y_m.data(), p.z_m.data(), p.n};
}
}  // namespace

ConductionModule::ConductionModule(core::SimulationState& s) : C_d_(s.config.conduction_dt_factor) {
  const auto& c = s.config;
  g_.kernel = c.kernel;
  g_.h_m = c.h_m();
  // The tolerance admits lattice neighbours exactly one contact distance apart.
  g_.contact_m = c.contact_distance_ratio * c.spacing_m * (1.0 + 1e-9);
  g_.weight_scale = c.laplacian_correction ? 1.0 / lattice_laplacian_moment(c.kernel, c.smoothing_ratio) : 1.0;
  auto& p = s.particles;
  // Moving geometry can change grains (melt leaves its grain, freezes onto another, or leaves
  // the domain: core::kDepartedGrain conducts with nothing), so the sweep reads them.
  multi_grain_ = core::geometry_moves(s) ||
                 std::any_of(p.grain_id.begin(), p.grain_id.end(), [&](std::int32_t g) { return g != p.grain_id[0]; });
  const std::int32_t* grain = multi_grain_ ? p.grain_id.data() : nullptr;
  if (core::geometry_moves(s)) {
    GradedPlate::from_state(s);   // refuses a graded plate with moving geometry
    moving_.emplace(g_, c.verlet_skin_ratio * c.spacing_m);
    moving_->update(positions(p), s.box, grain);
    p.registry.record("conduction.verlet_list", "conduction", moving_->bytes());
  } else {
    frozen_.emplace();
    graded_ = GradedPlate::from_state(s);
    frozen_->build(positions(p), s.box, g_, p.volume_m3.data(), grain, graded_ ? graded_->h_m().data() : nullptr);
    p.registry.record("conduction.csr", "conduction", frozen_->bytes());
  }
  s.neighbours = &pairs();
  if (s.scene.at("numerics").at("conduction_integrator").get<std::string>() == "rkl2") {
    rkl2_.emplace(s);
    p.registry.record("conduction.rkl2_stages", "conduction", 6 * p.n * sizeof(double) + 2 * p.n);
  }
}

const neighbors::PairList& ConductionModule::pairs() const {
  return frozen_ ? frozen_->pairs() : moving_->list().pairs();
}

double ConductionModule::explicit_dt_s(const core::SimulationState& s) const {
  return C_d_ * s.min_rhoc_over_k * g_.h_m * g_.h_m;
}

double ConductionModule::stable_dt_s(const core::SimulationState& s) const {
  return rkl2_ ? rkl2_->bound_s(s) : explicit_dt_s(s);
}

void ConductionModule::sweep(core::SimulationState& s, const double* T, const double* k, double* P) {
  auto& p = s.particles;
  if (frozen_) {
    frozen_->add_power(T, k, P, s.active.rows(), s.active.size());
    return;
  }
  const std::int32_t* grain = multi_grain_ ? p.grain_id.data() : nullptr;
  moving_->add_power(positions(p), s.box, {T, k, p.volume_m3.data()}, grain, P, s.active.rows(), s.active.size());
}

void ConductionModule::add_power(core::SimulationState& s) {
  auto& p = s.particles;
  if (graded_) graded_->check_below_solidus(s);
  if (moving_ && moving_->update(positions(p), s.box, multi_grain_ ? p.grain_id.data() : nullptr)) {
    const auto& list = moving_->list();
    if (list.last_partial())
      s.active.note_new_pairs(list.searched().data(), list.searched().size());
    else
      s.active.set_pairs(&list.pairs());
  }
  if (!rkl2_) sweep(s, p.T_K.data(), p.k_W_per_mK.data(), p.power_W.data());
}

bool ConductionModule::advance_enthalpy(core::SimulationState& s, core::EnthalpyUpdate& u) {
  if (!rkl2_) return false;
  u = rkl2_->advance(s, [&](const double* T, const double* k, double* P) { sweep(s, T, k, P); }, core::geometry_moves(s));
  return true;
}

nlohmann::json ConductionModule::report() const {
  const auto& pl = pairs();
  nlohmann::json j = {{"path", frozen_ ? "frozen" : "moving"},
          {"pairs", pl.nnz()},
          {"neighbours_per_particle", pl.rows() ? double(pl.nnz()) / double(pl.rows()) : 0.0},
          {"h_m", g_.h_m},
          {"kernel", kernel_name(g_.kernel)},
          {"laplacian_scale", g_.weight_scale},
          {"integrator", rkl2_ ? nlohmann::json(rkl2_->report()) : nlohmann::json("explicit")},
          {"verlet_rebuilds", moving_ ? moving_->list().rebuilds() : 0},
          {"verlet_partial_rebuilds", moving_ ? moving_->list().partial_rebuilds() : 0},
          // Rows the rebuilds searched, a full build counting every particle.
          {"verlet_rows_searched", moving_ ? moving_->list().rows_searched() : 0},
          // Moving path: the share of pair weights recomputed from positions per sweep (the
          // rest came from the cache: neither end had moved).
          {"weights_recomputed_fraction",
           moving_ && moving_->weights_visited()
               ? double(moving_->weights_recomputed()) / double(moving_->weights_visited())
               : 0.0}};
  if (graded_) j["graded_plate"] = graded_->report();
  return j;
}

std::unique_ptr<core::Module> make_conduction(core::SimulationState& s) { return std::make_unique<ConductionModule>(s); }

namespace {

// Lattice points (other than the centre) within `radius` (in spacings) of a lattice point: the
// neighbour row length of a particle inside the plate, the densest region of a scene.
std::size_t lattice_neighbours(double radius) {
  const int r = static_cast<int>(std::ceil(radius));
  std::size_t n = 0;
  for (int i = -r; i <= r; ++i)
    for (int j = -r; j <= r; ++j)
      for (int k = -r; k <= r; ++k)
        if ((i || j || k) && double(i * i + j * j + k * k) < radius * radius) ++n;
  return n;
}

core::ModuleMemory conduction_memory(const core::RunConfig& c, bool moves) {
  core::ModuleMemory m;
  const double radius = kKernelSupport * c.smoothing_ratio + (moves ? c.verlet_skin_ratio : 0.0);
  m.neighbours_per_particle = lattice_neighbours(radius);
  // A row: neighbour ids (4 B) + moving, the cached pair weight (float), both in slots with
  // len/16 + 4 entries of room (neighbors/cell_list.hpp), or frozen, each pair stored once more
  // with its weight (int32 + float per pair: 4 B per neighbour); plus the row start (moving: the
  // row end, the slot's room, the search flag and the reference position; frozen: the stored
  // rows' start and groups of four, the sweep's interleaved T and k and two flags).
  const double per_pair = sizeof(std::uint32_t) + sizeof(float);
  if (moves) {
    m.bytes_per_particle = (m.neighbours_per_particle * 17.0 / 16.0 + 4.0) * per_pair + 2 * sizeof(std::size_t) +
                           sizeof(std::uint32_t) + sizeof(std::uint8_t) + 3 * sizeof(double);
  } else {
    m.bytes_per_particle = m.neighbours_per_particle * per_pair + 2 * sizeof(std::size_t) + sizeof(std::uint32_t) +
                           2 * sizeof(double) + 2 * sizeof(std::uint8_t);
  }
  return m;
}

}  // namespace

core::ModuleSpec conduction_module() {
  core::ModuleSpec m{"conduction",
                     "Cleary-Monaghan SPH heat conduction, contact conduction between grains",
                     {core::Field::enthalpy, core::Field::temperature, core::Field::temperature_prev,
                      core::Field::conductivity, core::Field::volume, core::Field::power},
                     {},
                     true,
                     "",
                     false,
                     &make_conduction};
  m.memory = &conduction_memory;
  return m;
}

}  // namespace lpbf::sph
