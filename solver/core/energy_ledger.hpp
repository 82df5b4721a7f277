#pragma once
// Where the energy went (physics.md 11.6): every source books exactly the energy it gave the
// particles with the same dt the enthalpy update uses, so
//   stored = laser_absorbed - radiated - plate - evaporated
// holds to round-off in an explicit scheme; balance_error_rel measures how far it is off.
// stored_J is sum m (H - H_initial) over all particles.
#include <nlohmann/json_fwd.hpp>

namespace lpbf::core {

struct EnergyLedger {
  double laser_absorbed_J = 0.0;
  double radiated_J = 0.0;
  double plate_J = 0.0;        // into the build plate below the resolved part (sink or fixed bottom)
  double evaporated_J = 0.0;   // enthalpy above H(T_cap) (the cap), plus recoil's Hertz-Knudsen loss
  double initial_stored_J = 0.0;
  double stored_J = 0.0;       // refreshed by the caller (update_stored)

  double expected_stored_J() const { return laser_absorbed_J - radiated_J - plate_J - evaporated_J; }
  // |stored - expected| / the largest energy flow (absorbed, |stored|, losses); 0 when nothing flowed.
  double balance_error_rel() const;
  nlohmann::json to_json() const;
};

}  // namespace lpbf::core
