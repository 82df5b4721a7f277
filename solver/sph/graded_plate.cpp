#include "solver/sph/graded_plate.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"

namespace lpbf::sph {

std::optional<GradedPlate> GradedPlate::from_state(const core::SimulationState& s) {
  GradedPlate g;
  g.layout_ = core::plate_layout(s.scene, s.config);
  if (!g.layout_.graded()) return std::nullopt;
  core::require_frozen_geometry_for_grading(s);
  const auto& p = s.particles;
  g.h_m_.resize(p.n);
  g.coarse_.resize(p.n);
  const double fine = s.config.spacing_m;
  for (std::size_t i = 0; i < p.n; ++i) {
    const double spacing = g.layout_.spacing_at(p.z_m[i]);
    g.h_m_[i] = s.config.smoothing_ratio * spacing;
    g.coarse_[i] = spacing > fine;
    g.coarse_count_ += g.coarse_[i];
  }
  return g;
}

nlohmann::json GradedPlate::report() const {
  nlohmann::json layers = nlohmann::json::array();
  for (const auto& l : layout_.layers)
    layers.push_back({{"spacing_m", l.spacing_m}, {"z_lo_m", l.z_lo_m}, {"z_hi_m", l.z_hi_m}, {"particles", l.particles()}});
  return {{"depth_m", layout_.graded_depth_m()}, {"layers", layers}, {"coarse_particles", coarse_count_}};
}

void GradedPlate::check_below_solidus(const core::SimulationState& s) const {
  const auto& p = s.particles;
  const double solidus = s.material->solidus_K();
  const std::uint32_t* rows = s.active.rows();
  const std::size_t n = s.active.size();
  // One flag per active row: far cheaper than the pair sweep it precedes.
  std::size_t hit = p.n;
  for (std::size_t r = 0; r < n && hit == p.n; ++r)
    if (coarse_[rows[r]] && p.T_K[rows[r]] >= solidus) hit = rows[r];
  if (hit == p.n) return;
  throw Error(fmt::format(
      "graded plate: a particle of the {:g} m lattice at z = {:.4g} m reached the solidus ({:.6g} K >= {:.6g} K) at "
      "t = {:.4g} s: the melt pool reaches the coarse layers, which start {:g} m below the plate top. Particles that "
      "melt must be at numerics.spacing_m: set domain.plate_graded_depth_m deeper than {:.3g} m (twice the pool depth "
      "is the safe choice) or 0 (uniform)",
      layout_.spacing_at(p.z_m[hit]), p.z_m[hit], p.T_K[hit], solidus, s.t_s, layout_.graded_depth_m(), -p.z_m[hit]));
}

}  // namespace lpbf::sph
