#include "solver/sph/viscosity.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"

namespace lpbf::sph {

namespace {
// Krieger-Dougherty: maximum packing and intrinsic viscosity of the solid "suspension".
constexpr double kMaxPacking = 0.6;
constexpr double kIntrinsic = 2.5;
}  // namespace

ViscositySpec ViscositySpec::from_scene(const nlohmann::json& s) {
  const auto& m = s.at("material");
  ViscositySpec v;
  v.liquidus_K = m.at("liquidus_K").get<double>();
  v.at_liquidus_Pa_s = m.at("viscosity_at_liquidus_Pa_s").get<double>();
  v.high_T_K = m.at("viscosity_high_T_K").get<double>();
  v.at_high_T_Pa_s = m.at("viscosity_at_high_T_Pa_s").get<double>();
  v.mushy_cap_Pa_s = m.at("mushy_viscosity_cap_Pa_s").get<double>();
  if (!m.at("viscosity_Pa_s").is_null()) v.pinned_Pa_s = m.at("viscosity_Pa_s").get<double>();
  return v;
}

Viscosity::Viscosity(const ViscositySpec& s) : spec_(s) {
  if (s.pinned_Pa_s > 0.0) return;
  if (!(s.high_T_K > s.liquidus_K))
    throw Error(fmt::format("scene: material.viscosity_high_T_K = {} must be above material.liquidus_K = {}",
                            s.high_T_K, s.liquidus_K));
  if (!(s.at_liquidus_Pa_s > s.at_high_T_Pa_s && s.at_high_T_Pa_s > 0.0))
    throw Error(fmt::format("scene: material.viscosity_at_liquidus_Pa_s = {} must exceed "
                            "material.viscosity_at_high_T_Pa_s = {} > 0 (a liquid thins as it heats)",
                            s.at_liquidus_Pa_s, s.at_high_T_Pa_s));
  if (!(s.mushy_cap_Pa_s >= s.at_liquidus_Pa_s))
    throw Error(fmt::format("scene: material.mushy_viscosity_cap_Pa_s = {} must be at least "
                            "material.viscosity_at_liquidus_Pa_s = {}",
                            s.mushy_cap_Pa_s, s.at_liquidus_Pa_s));
  E_R_ = std::log(s.at_liquidus_Pa_s / s.at_high_T_Pa_s) / (1.0 / s.liquidus_K - 1.0 / s.high_T_K);
  mu0_ = s.at_liquidus_Pa_s * std::exp(-E_R_ / s.liquidus_K);
}

double Viscosity::liquid_Pa_s(double T) const {
  if (spec_.pinned_Pa_s > 0.0) return spec_.pinned_Pa_s;
  return mu0_ * std::exp(E_R_ / T);
}

double Viscosity::of(double T, double f_l) const {
  if (spec_.pinned_Pa_s > 0.0) return spec_.pinned_Pa_s;
  const double mu_l = liquid_Pa_s(T);
  if (f_l >= 1.0) return mu_l;
  const double x = 1.0 - (1.0 - f_l) / kMaxPacking;
  if (x <= 0.0) return spec_.mushy_cap_Pa_s;
  return std::min(spec_.mushy_cap_Pa_s, mu_l * std::pow(x, -kIntrinsic * kMaxPacking));
}

double Viscosity::max_Pa_s() const {
  return spec_.pinned_Pa_s > 0.0 ? spec_.pinned_Pa_s : spec_.mushy_cap_Pa_s;
}

}  // namespace lpbf::sph
