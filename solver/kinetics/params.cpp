// Parameters of the phase models: defaults, the embedded nose-curve file, scene overrides,
// validation, and the model factory.
#include <cmath>

#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/kinetics/jmak.hpp"
#include "solver/kinetics/kinetics.hpp"
#include "solver/kinetics/models.hpp"
#include "solver/kinetics/nose_file.hpp"
#include "ti64_kinetics_toml.hpp"  // generated: kTi64KineticsToml, the text of ti64_kinetics.toml

namespace lpbf::kinetics {

Initial initial_from_string(std::string_view name) {
  if (name == "alpha_ms") return Initial::alpha_ms;
  if (name == "beta") return Initial::beta;
  throw Error(fmt::format("unknown initial microstructure '{}': expected \"alpha_ms\" or \"beta\"", name));
}

void PhaseState::set(std::size_t i, Initial init) {
  const bool ms = init == Initial::alpha_ms;
  beta[i] = ms ? 0.0 : 1.0;
  alpha_gb[i] = 0.0;
  alpha_wid[i] = 0.0;
  alpha_ms[i] = ms ? 1.0 : 0.0;
  alpha_ms_at_decomp_start[i] = alpha_ms[i];
  cooling_rate_K_per_s[i] = 0.0;
}

void PhaseState::resize(std::size_t n, Initial init) {
  const std::size_t old = size();
  for (auto* v : {&beta, &alpha_gb, &alpha_wid, &alpha_ms, &alpha_ms_at_decomp_start, &cooling_rate_K_per_s})
    v->resize(n);
  for (std::size_t i = old; i < n; ++i) set(i, init);
}

namespace {

NoseCurve read_nose(const toml::table& root, std::string_view section, std::string_view source) {
  const auto* t = root[section].as_table();
  if (!t) throw Error(fmt::format("{}: missing table [{}]", source, section));
  auto get = [&](std::string_view key) {
    const auto v = (*t)[key].value<double>();
    if (!v || !std::isfinite(*v))
      throw Error(fmt::format("{}: [{}] {} must be a finite number", source, section, key));
    return *v;
  };
  NoseCurve c;
  c.T_min_K = get("T_min_K");
  c.T_top_1pct_K = get("T_top_1pct_K");
  c.ln_t0_1pct = get("ln_t0_1pct");
  c.Q_1pct_K = get("Q_1pct_K");
  c.B_1pct_K3 = get("B_1pct_K3");
  c.p_1pct = get("p_1pct");
  c.T_top_50pct_K = get("T_top_50pct_K");
  c.ln_t0_50pct = get("ln_t0_50pct");
  c.Q_50pct_K = get("Q_50pct_K");
  c.B_50pct_K3 = get("B_50pct_K3");
  c.p_50pct = get("p_50pct");
  return c;
}

}  // namespace

double gb_wid_crossing_K(const Params& p) {
  const double top = std::min({p.nose_gb.T_top_1pct_K, p.nose_wid.T_top_1pct_K, p.beta_transus_K});
  // Scan down from the transus in 0.5 K steps for the first temperature where wid is faster.
  for (double T = top - 0.5; T > p.nose_gb.T_min_K; T -= 0.5)
    if (nose_ln_t1(p.nose_wid, T) < nose_ln_t1(p.nose_gb, T)) return T;
  return p.nose_gb.T_min_K;
}

void load_nose_curves(std::string_view toml_text, std::string_view source, Params& p) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}: {}", source, e.source().begin.line, e.description()));
  }
  p.nose_gb = read_nose(root, "alpha_gb", source);
  p.nose_wid = read_nose(root, "alpha_wid", source);
  p.nz_gb_above_K = gb_wid_crossing_K(p);
}

Params default_params() {
  static const Params defaults = [] {
    Params p;
    load_nose_curves(kTi64KineticsToml, "solver/kinetics/ti64_kinetics.toml", p);
    return p;
  }();
  return defaults;
}

Params params_from_scene(const nlohmann::json& scene) {
  Params p = default_params();
  auto num = [&](std::string_view key) { return io::scene_value(scene, key).get<double>(); };
  auto str = [&](std::string_view key) { return io::scene_value(scene, key).get<std::string>(); };
  p.solidus_K = num("material.solidus_K");
  p.beta_transus_K = num("kinetics.beta_transus_K");
  p.Ms_K = num("kinetics.Ms_K");
  p.km_b_per_K = num("kinetics.km_b_per_K");
  p.martensite_full_rate_K_per_s = num("kinetics.martensite_full_rate_K_per_s");
  p.martensite_partial_rate_K_per_s = num("kinetics.martensite_partial_rate_K_per_s");
  p.substep_max_K = num("kinetics.substep_max_K");
  p.rate_smoothing_K = num("kinetics.rate_smoothing_K");
  const auto eq = str("kinetics.equilibrium");
  p.equilibrium = eq == "kelly" ? Equilibrium::kelly : eq == "nitzler" ? Equilibrium::nitzler : Equilibrium::murgau;
  p.alpha_split = str("kinetics.alpha_split") == "parallel" ? AlphaSplit::parallel : AlphaSplit::sequential;
  p.decomposition_time_unit =
      str("kinetics.decomposition_time_unit") == "seconds" ? TimeUnit::seconds : TimeUnit::minutes;
  const auto above = str("kinetics.above_transus");
  p.above_transus = above == "reset" ? AboveTransus::reset : above == "decay" ? AboveTransus::decay : AboveTransus::dissolve;
  p.nz_gb_above_K = gb_wid_crossing_K(p);  // the transus may have moved
  return p;
}

void validate_params(const Params& p) {
  auto need = [](bool ok, std::string_view what) {
    if (!ok) throw Error(fmt::format("kinetics parameters: {}", what));
  };
  need(p.Ms_K > 0 && p.Ms_K < p.beta_transus_K, "expected 0 < Ms_K < beta_transus_K");
  need(p.beta_transus_K < p.solidus_K, "expected beta_transus_K < material.solidus_K");
  need(p.substep_max_K > 0 && p.rate_smoothing_K >= 0, "expected substep_max_K > 0 and rate_smoothing_K >= 0");
  need(p.km_b_per_K >= 0 && p.nz_am_b_per_K >= 0, "expected Koistinen-Marburger b >= 0");
  need(p.martensite_partial_rate_K_per_s <= p.martensite_full_rate_K_per_s,
       "expected martensite_partial_rate_K_per_s <= martensite_full_rate_K_per_s");
  need(!p.decomp_T_K.empty() && p.decomp_T_K.size() == p.decomp_k.size() && p.decomp_k.size() == p.decomp_n.size(),
       "martensite decomposition table: T, k, n must have the same non-zero length");
  for (std::size_t i = 0; i < p.decomp_T_K.size(); ++i) {
    need(p.decomp_k[i] > 0 && p.decomp_n[i] > 0, "martensite decomposition table: expected k > 0 and n > 0");
    need(i == 0 || p.decomp_T_K[i] > p.decomp_T_K[i - 1], "martensite decomposition table: T must increase");
  }
  for (const NoseCurve* c : {&p.nose_gb, &p.nose_wid})
    need(c->T_min_K > 0 && c->T_top_1pct_K > c->T_min_K && c->T_top_50pct_K > c->T_min_K,
         "nose curve: expected 0 < T_min_K < T_top_1pct_K, T_top_50pct_K");
}

std::unique_ptr<PhaseModel> make_phase_model(std::string_view name, const Params& params) {
  validate_params(params);
  if (name == "murgau") return make_murgau_model(params);
  if (name == "nitzler") return make_nitzler_model(params);
  throw Error(fmt::format("unknown kinetics model '{}': expected \"murgau\" or \"nitzler\"", name));
}

}  // namespace lpbf::kinetics
