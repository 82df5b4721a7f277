#pragma once
// Rung 0 of the fidelity ladder as a whole case: `physics.enable = ["analytic"]` builds no
// particles and runs no time loop; the Eagar-Tsai quasi-steady field (eagar_tsai.hpp) of the
// scene's laser on a semi-infinite body gives the summary.json of the data contract. What the
// model cannot give (phase fractions, keyhole depth) is null, never estimated.
#include <nlohmann/json.hpp>

#include "solver/core/module.hpp"

#include "solver/metrics/eagar_tsai.hpp"

namespace lpbf::metrics {

// The model inputs a resolved scene implies: A P, v, w = spot_diameter / 2, T0 = numerics.initial_T_K,
// and constant k and rho c — the pinned material values, or else the effective values of the
// temperature-dependent preset over [T0, solidus] (mean k; rho(T0) times the mean c_p, i.e. the
// sensible heat to reach the solidus divided by the temperature rise).
EagarTsaiInputs analytic_inputs(const nlohmann::json& resolved_scene);

// summary.json of the analytic case (status ok, melt_pool, cooling_rate_K_per_s, phases = null,
// energy, counts, timing, physics = ["analytic"], provenance, and under modules.analytic the
// inputs used and the model's assumptions). Throws lpbf::Error for non-physical inputs.
nlohmann::json solve_analytic(const nlohmann::json& resolved_scene);

// The module's registration: name, fields, needs, parameters (solver/run/module_table.cpp lists it).
core::ModuleSpec analytic_module();

}  // namespace lpbf::metrics
