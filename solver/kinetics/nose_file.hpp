#pragma once
// The nose-curve material file (solver/kinetics/ti64_kinetics.toml): tables [alpha_gb] and
// [alpha_wid] with the NoseCurve constants. The default file is embedded at build time;
// scripts/fit-kinetics rewrites it.
#include <string_view>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

// Replace p.nose_gb / p.nose_wid (and the derived nz_gb_above_K) from TOML text; `source`
// names the file in errors. Throws lpbf::Error.
void load_nose_curves(std::string_view toml_text, std::string_view source, Params& p);

// The temperature below the transus where alpha_wid's 1 % curve first lies left of alpha_gb's;
// above it grain-boundary alpha nucleates first, and the nitzler model reports alpha_s formed
// there as alpha_gb.
double gb_wid_crossing_K(const Params& p);

// Throws lpbf::Error if the parameters are inconsistent (Ms above the transus, ...).
void validate_params(const Params& p);

}  // namespace lpbf::kinetics
