#include "campaign/store/summary_columns.hpp"

#include <string_view>

#include <fmt/core.h>

namespace lpbf::campaign {

using nlohmann::json;

const std::vector<SummaryColumn>& summary_columns() {
  // Phase fractions: "phases": {"melted": {...}, "whole": {...}} (solver/metrics/summary.cpp);
  // "bed" is accepted for the whole-bed block too.
  static const std::vector<SummaryColumn> cols = {
      {"reason", 'T', {"/reason"}, false},
      {"melt_width_m", 'R', {"/melt_pool/width_m"}, true},
      {"melt_depth_m", 'R', {"/melt_pool/depth_m"}, true},
      {"melt_length_m", 'R', {"/melt_pool/length_m"}, true},
      {"max_T_K", 'R', {"/melt_pool/max_T_K"}, true},
      {"melted_volume_m3", 'R', {"/melt_pool/melted_volume_m3"}, false},
      {"keyhole_depth_m", 'R', {"/melt_pool/keyhole_depth_m"}, false},
      {"regime", 'T', {"/melt_pool/regime"}, false},
      {"regime_criterion", 'T', {"/melt_pool/regime_criterion"}, false},
      {"cooling_median_K_per_s", 'R', {"/cooling_rate_K_per_s/median"}, false},
      {"cooling_p90_K_per_s", 'R', {"/cooling_rate_K_per_s/p90"}, false},
      {"cooling_max_K_per_s", 'R', {"/cooling_rate_K_per_s/max"}, false},
      {"cooling_definition", 'T', {"/cooling_rate_K_per_s/definition"}, false},
      {"beta", 'R', {"/phases/melted/beta"}, false},
      {"alpha_ms", 'R', {"/phases/melted/alpha_ms"}, false},
      {"alpha_wid", 'R', {"/phases/melted/alpha_wid"}, false},
      {"alpha_gb", 'R', {"/phases/melted/alpha_gb"}, false},
      {"bed_beta", 'R', {"/phases/whole/beta", "/phases/bed/beta"}, false},
      {"bed_alpha_ms", 'R', {"/phases/whole/alpha_ms", "/phases/bed/alpha_ms"}, false},
      {"bed_alpha_wid", 'R', {"/phases/whole/alpha_wid", "/phases/bed/alpha_wid"}, false},
      {"bed_alpha_gb", 'R', {"/phases/whole/alpha_gb", "/phases/bed/alpha_gb"}, false},
      {"laser_absorbed_J", 'R', {"/energy/laser_absorbed_J"}, false},
      {"stored_J", 'R', {"/energy/stored_J"}, false},
      {"radiated_J", 'R', {"/energy/radiated_J"}, false},
      {"plate_J", 'R', {"/energy/plate_J"}, false},
      {"evaporated_J", 'R', {"/energy/evaporated_J"}, false},
      {"energy_balance_error_rel", 'R', {"/energy/balance_error_rel"}, true},
      {"grains", 'I', {"/counts/grains"}, false},
      {"particles", 'I', {"/counts/particles"}, false},
      {"steps", 'I', {"/counts/steps"}, false},
      {"solver_wall_s", 'R', {"/timing/wall_s"}, false},
      {"per_module_s_json", 'J', {"/timing/per_module_s"}, false},
      {"physics_json", 'J', {"/physics"}, false},
  };
  return cols;
}

json summary_value(const json& s, const SummaryColumn& c) {
  for (const char* p : c.pointers) {
    const json::json_pointer ptr(p);
    if (s.contains(ptr)) return s.at(ptr);
  }
  return nullptr;
}

std::string check_summary(const json& s, bool& nonfinite) {
  nonfinite = false;
  std::string problems;
  // A track that melted nothing has no pool extents to report; everything else must be there.
  const bool no_melt = s.contains("/melt_pool/regime"_json_pointer) && s["melt_pool"]["regime"] == "no_melting";
  for (const auto& c : summary_columns()) {
    if (!c.required_when_ok) continue;
    if (no_melt && std::string_view(c.pointers[0]).starts_with("/melt_pool/") && std::string_view(c.pointers[0]) != "/melt_pool/max_T_K")
      continue;
    bool present = false;
    for (const char* p : c.pointers) present |= s.contains(json::json_pointer(p));
    const json v = summary_value(s, c);
    if (!present) {
      problems += fmt::format("{}{} missing", problems.empty() ? "" : ", ", c.pointers[0] + 1);
    } else if (v.is_null()) {
      nonfinite = true;
      problems += fmt::format("{}{} is null (NaN/Inf)", problems.empty() ? "" : ", ", c.pointers[0] + 1);
    } else if ((c.type == 'R' || c.type == 'I') && !v.is_number()) {
      problems += fmt::format("{}{} is not a number", problems.empty() ? "" : ", ", c.pointers[0] + 1);
    }
  }
  return problems;
}

}  // namespace lpbf::campaign
