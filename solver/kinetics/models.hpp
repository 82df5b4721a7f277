#pragma once
// Constructors of the concrete phase models (make_phase_model dispatches on the name).
#include <memory>

#include "solver/kinetics/kinetics.hpp"

namespace lpbf::kinetics {

std::unique_ptr<PhaseModel> make_murgau_model(const Params& p);
std::unique_ptr<PhaseModel> make_nitzler_model(const Params& p);

}  // namespace lpbf::kinetics
