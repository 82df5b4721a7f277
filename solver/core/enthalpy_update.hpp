#pragma once
// One explicit enthalpy step for the listed particles (physics.md 2.2): H += dt P / m, then
// T = T(H) and the temperature-dependent k(T) the next conduction sweep reads. With
// `volume_follows_density` (moving particles) also V = m / rho(T); a frozen geometry keeps the
// volumes of its particles (they do not move, so rho(T) cannot change their size: thermal
// expansion is outside a frozen bed).
// The accumulated power P is consumed (reset to 0).
//  - Enthalpy cap: H above H(T_cap) (material.temperature_cap_K, the boiling point unless recoil
//    models evaporation) is cut back to H(T_cap) and the excess m (H - H_cap) is booked as
//    evaporated energy (no vapour is modelled; the energy leaves the system).
//  - Dirichlet particles (flag::fixed_T) keep H; the energy they received, P dt, is booked as
//    `fixed_J` (the caller books it to the boundary it models, e.g. a fixed-temperature plate).
// Also returns the smallest rho c_p / k among the updated particles (the conduction time-step
// bound of the next step, physics.md 2.3; melt parked outside the domain, kDepartedGrain,
// conducts with nothing and is left out), the largest T, and whether every T is finite.
#include <cstddef>
#include <cstdint>
#include <limits>

#include "solver/core/material.hpp"
#include "solver/core/particles.hpp"

namespace lpbf::core {

struct EnthalpyUpdate {
  double evaporated_J = 0.0;
  double fixed_J = 0.0;
  double min_rhoc_over_k = std::numeric_limits<double>::infinity();
  double max_T_K = -std::numeric_limits<double>::infinity();
  bool finite = true;
  std::size_t newly_hot = 0;   // members whose T left the active set's reference band
};

struct HotBand {
  std::uint8_t* flags = nullptr;   // ActiveSet::pending_flags(); nullptr: not tracking
  double T_ref_K = 0.0, threshold_K = 0.0;
};

EnthalpyUpdate advance_enthalpy(ParticleStore& s, const Material& m, double dt_s, const std::uint32_t* rows,
                                std::size_t nrows, const HotBand& band = {}, bool volume_follows_density = false);

// Set H, T, k and V = m / rho(T) of every particle from a temperature (allocates those fields for `owner`).
void initialise_thermal_state(ParticleStore& s, const Material& m, double T_K, std::string_view owner);
// Refresh T and k from H for every particle (after H was set directly); volumes stay.
void refresh_from_enthalpy(ParticleStore& s, const Material& m);

// sum m H over all particles [J].
double stored_enthalpy_J(const ParticleStore& s);

}  // namespace lpbf::core
