// THE module table: every effect a scene can enable, in stepping order. Adding an effect is
// adding its .hpp/.cpp pair and one row here.
#include "solver/core/module.hpp"
#include "solver/metrics/analytic_case.hpp"
#include "solver/sph/conduction.hpp"
#include "solver/sph/grain_contact.hpp"
#include "solver/sph/kinetics_coupling.hpp"
#include "solver/sph/laser_heating.hpp"
#include "solver/sph/melt_flow.hpp"
#include "solver/sph/phase_change.hpp"
#include "solver/sph/plate_sink.hpp"
#include "solver/sph/radiation.hpp"
#include "solver/sph/recoil.hpp"

namespace lpbf::core {

using F = Field;

const std::vector<ModuleSpec>& module_table() {
  static const std::vector<ModuleSpec> table = {
      {"laser", "ray-traced Gaussian beam along the scan path (heat source)", {F::power, F::temperature}, {}, false,
       "conduction", false, &sph::make_laser_heating},
      {"conduction", "Cleary-Monaghan SPH heat conduction, contact conduction between grains",
       {F::enthalpy, F::temperature, F::temperature_prev, F::conductivity, F::volume, F::power}, {}, true, "", false,
       &sph::make_conduction},
      {"radiation", "grey-body loss of chamber-facing surface particles", {F::temperature, F::power}, {"conduction"}, true,
       "", false, &sph::make_radiation},
      {"plate_sink", "semi-infinite build plate below the resolved part (Duhamel)", {F::temperature, F::power},
       {"conduction"}, true, "", false, &sph::make_plate_sink},
      {"phase_change", "latent heat over the mushy zone, liquid fraction", {F::temperature, F::liquid_fraction},
       {"conduction"}, true, "", false, &sph::make_phase_change},
      {"kinetics", "Ti-6Al-4V phase fractions from each particle's temperature history",
       {F::temperature, F::temperature_prev}, {"conduction"}, true, "", false, &sph::make_kinetics},
      {"melt_flow", "weakly compressible SPH flow of the melt (sub-cycled where liquid)", {F::velocity, F::force},
       {"conduction", "phase_change"}, true, "", true, &sph::make_melt_flow},
      {"recoil", "Clausius-Clapeyron recoil pressure and Hertz-Knudsen evaporation on the liquid surface",
       {F::temperature, F::power, F::force}, {"melt_flow"}, true, "", true, &sph::make_recoil},
      {"grain_contact", "rigid grains moved by the melt, spring-dashpot contacts between their particles",
       {F::velocity, F::force}, {"melt_flow"}, true, "", true, &sph::make_grain_contact},
      {"analytic", "Eagar-Tsai moving Gaussian source on a semi-infinite body", {}, {}, true, "", false, nullptr,
       &metrics::solve_analytic},
  };
  return table;
}

}  // namespace lpbf::core
