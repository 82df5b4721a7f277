#include "campaign/scene_toml.hpp"

#include <fmt/core.h>

namespace lpbf::campaign {

namespace {

std::string value(const nlohmann::json& v) {
  if (v.is_number_float()) {
    // Shortest round-trip digits; a '.0' keeps it a TOML float.
    auto s = fmt::format("{}", v.get<double>());
    if (s.find_first_of(".en") == std::string::npos) s += ".0";
    return s;
  }
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + value(v[i]);
    return s + "]";
  }
  return v.dump();  // integers, booleans, strings (JSON escapes are valid TOML basic-string escapes)
}

}  // namespace

std::string scene_to_toml(const nlohmann::json& scene) {
  std::string out = "# Resolved scene of one campaign case (every key explicit).\n";
  for (const auto& [table, keys] : scene.items()) {
    out += fmt::format("\n[{}]\n", table);
    for (const auto& [key, v] : keys.items())
      if (!v.is_null()) out += fmt::format("{} = {}\n", key, value(v));
  }
  return out;
}

}  // namespace lpbf::campaign
