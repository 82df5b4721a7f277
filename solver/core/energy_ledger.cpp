#include "solver/core/energy_ledger.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace lpbf::core {

double EnergyLedger::balance_error_rel() const {
  const double scale = std::max({laser_absorbed_J, std::abs(stored_J), radiated_J + plate_J + evaporated_J});
  if (scale <= 0.0) return 0.0;
  return std::abs(stored_J - expected_stored_J()) / scale;
}

nlohmann::json EnergyLedger::to_json() const {
  return {{"laser_absorbed_J", laser_absorbed_J}, {"stored_J", stored_J},          {"radiated_J", radiated_J},
          {"plate_J", plate_J},                   {"evaporated_J", evaporated_J}, {"balance_error_rel", balance_error_rel()}};
}

}  // namespace lpbf::core
