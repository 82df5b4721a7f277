#include "solver/sph/phase_change.hpp"

#include <algorithm>

#include "solver/base/parallel.hpp"

namespace lpbf::sph {

PhaseChangeModule::PhaseChangeModule(core::SimulationState& s) {
  auto& p = s.particles;
  p.require(core::Field::liquid_fraction, "phase_change");
  for (std::size_t i = 0; i < p.n; ++i) p.liquid_fraction[i] = s.material->liquid_fraction(p.T_K[i]);
}

void PhaseChangeModule::after_update(core::SimulationState& s) {
  auto& p = s.particles;
  const std::uint32_t* rows = s.active.rows();
  const std::size_t n = s.active.size();
  const double Ts = s.material->solidus_K();
  const double inv = 1.0 / (s.material->liquidus_K() - Ts);
  double* fl = p.liquid_fraction.data();
  const double* T = p.T_K.data();
  double fmax = 0.0;
#pragma omp parallel for schedule(static, 1024) reduction(max : fmax) if (n >= kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t a = rows[i];
    const double f = std::clamp((T[a] - Ts) * inv, 0.0, 1.0);
    fl[a] = f;
    fmax = std::max(fmax, f);
  }
  max_liquid_fraction_seen_ = std::max(max_liquid_fraction_seen_, fmax);
}

nlohmann::json PhaseChangeModule::report() const { return {{"max_liquid_fraction", max_liquid_fraction_seen_}}; }

std::unique_ptr<core::Module> make_phase_change(core::SimulationState& s) {
  return std::make_unique<PhaseChangeModule>(s);
}

core::ModuleSpec phase_change_module() {
  core::ModuleSpec m{"phase_change",
                     "latent heat over the mushy zone, liquid fraction",
                     {core::Field::temperature, core::Field::liquid_fraction},
                     {"conduction"},
                     true,
                     "",
                     false,
                     &make_phase_change};
  return m;
}

}  // namespace lpbf::sph
