#include "solver/core/material.hpp"

#include <algorithm>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/core/module.hpp"

namespace lpbf::core {

namespace {
using namespace ti64;

std::optional<double> pinned(const nlohmann::json& m, const char* key) {
  const auto& v = m.at(key);
  if (v.is_null()) return std::nullopt;
  return v.get<double>();
}
}  // namespace

MaterialSpec MaterialSpec::from_scene(const nlohmann::json& s) {
  const auto& m = s.at("material");
  MaterialSpec spec;
  spec.preset = m.at("preset").get<std::string>();
  spec.conductivity_W_per_mK = pinned(m, "conductivity_W_per_mK");
  spec.density_kg_per_m3 = pinned(m, "density_kg_per_m3");
  spec.specific_heat_J_per_kgK = pinned(m, "specific_heat_J_per_kgK");
  spec.latent_heat_J_per_kg = m.at("latent_heat_J_per_kg").get<double>();
  spec.solidus_K = m.at("solidus_K").get<double>();
  spec.liquidus_K = m.at("liquidus_K").get<double>();
  spec.boiling_K = m.at("boiling_K").get<double>();
  spec.absorptivity = m.at("absorptivity").get<double>();
  spec.emissivity = m.at("emissivity").get<double>();
  if (!(spec.boiling_K > spec.liquidus_K))
    throw Error(fmt::format("scene: material.boiling_K = {} must be above material.liquidus_K = {}", spec.boiling_K,
                            spec.liquidus_K));
  const auto& enable = s.at("physics").at("enable");
  const bool evaporates = std::any_of(enable.begin(), enable.end(), [](const auto& name) {
    const ModuleSpec* spec = find_module(name.template get<std::string>());
    return spec && spec->evaporates;
  });
  spec.temperature_cap_K = pinned(m, "temperature_cap_K").value_or(evaporates ? 1.5 * spec.boiling_K : spec.boiling_K);
  if (!(spec.temperature_cap_K > spec.liquidus_K))
    throw Error(fmt::format("scene: material.temperature_cap_K = {} must be above material.liquidus_K = {}",
                            spec.temperature_cap_K, spec.liquidus_K));
  return spec;
}

MaterialSpec MaterialSpec::constant(double k, double rho, double cp, double latent, double solidus, double liquidus) {
  MaterialSpec spec;
  spec.conductivity_W_per_mK = k;
  spec.density_kg_per_m3 = rho;
  spec.specific_heat_J_per_kgK = cp;
  spec.latent_heat_J_per_kg = latent;
  spec.solidus_K = solidus;
  spec.liquidus_K = liquidus;
  spec.boiling_K = std::max(3100.0, liquidus + 1000.0);
  spec.temperature_cap_K = spec.boiling_K;
  return spec;
}

Material::Material(const MaterialSpec& spec, bool latent_heat) : spec_(spec), latent_(latent_heat) {
  const double Ts = spec_.solidus_K, Tl = spec_.liquidus_K, Tb = spec_.beta_transus_K;
  if (!(Tl > Ts)) throw Error("material: liquidus must be above solidus");
  const auto& cpin = spec_.specific_heat_J_per_kgK;
  pin_k_ = spec_.conductivity_W_per_mK.has_value();
  pin_rho_ = spec_.density_kg_per_m3.has_value();
  pin_cp_ = cpin.has_value();
  k_pinned_ = spec_.conductivity_W_per_mK.value_or(0.0);
  rho_pinned_ = spec_.density_kg_per_m3.value_or(0.0);
  cp_pinned_ = cpin.value_or(0.0);
  // Solid branches (c = c0 + b (T - T0)), then the mushy and liquid branches.
  struct Branch {
    double T0, c0, b;
  };
  std::array<Branch, 4> br{};
  std::size_t nb = 0;
  if (cpin) {
    br[nb++] = {kTref, *cpin, 0.0};
    c_mushy_ = *cpin;
  } else {
    br[nb++] = {kTref, cp_alpha_beta(kTref), 0.215};
    const double c_solid_at_Ts = Ts > Tb ? cp_beta(Ts) : cp_alpha_beta(Ts);
    if (Ts > Tb) br[nb++] = {Tb, cp_beta(Tb), 0.1801};
    c_mushy_ = 0.5 * (c_solid_at_Ts + kCpLiquid);
  }
  const double latent_rate = latent_ ? spec_.latent_heat_J_per_kg / (Tl - Ts) : 0.0;
  br[nb++] = {Ts, c_mushy_ + latent_rate, 0.0};
  br[nb++] = {Tl, cpin ? *cpin : kCpLiquid, 0.0};
  // Integrate H along the branches.
  double H0 = 0.0;
  for (std::size_t i = 0; i < nb; ++i) {
    if (i > 0) {
      const auto& p = br[i - 1];
      const double u = br[i].T0 - p.T0;
      H0 += p.c0 * u + 0.5 * p.b * u * u;
    }
    seg_[i] = {br[i].T0, H0, br[i].c0, br[i].b};
  }
  nseg_ = nb;
  H_cap_ = H(spec_.temperature_cap_K);
}

double Material::H(double T) const {
  std::size_t i = 0;
  while (i + 1 < nseg_ && T >= seg_[i + 1].T0) ++i;
  const Segment& s = seg_[i];
  const double u = T - s.T0;
  return s.H0 + s.c0 * u + 0.5 * s.b * u * u;
}

double Material::min_rhoc_over_k(double T_lo, double T_hi) const {
  double best = rho(T_lo) * cp(T_lo) / k(T_lo);
  const auto probe = [&](double T) {
    if (T >= T_lo && T <= T_hi) best = std::min(best, rho(T) * cp(T) / k(T));
  };
  for (double T = T_lo; T <= T_hi; T += 1.0) probe(T);
  for (double T : {spec_.beta_transus_K, spec_.solidus_K, spec_.liquidus_K, T_hi}) {
    probe(T);
    probe(std::nextafter(T, 0.0));
  }
  return best;
}

}  // namespace lpbf::core
