#include "campaign/identity.hpp"

#include <cmath>

#include "solver/base/sha256.hpp"
#include "solver/io/scene.hpp"

namespace lpbf::campaign {

using nlohmann::json;

json normalized(const json& j) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    return v == 0.0 ? json(0.0) : j;
  }
  if (j.is_array() || j.is_object()) {
    json out = j;
    for (auto& e : out) e = normalized(e);
    return out;
  }
  return j;
}

std::string case_key_text(const json& resolved_scene, const std::string& solver_identity) {
  return io::canonical_dump(json{{"scene", normalized(resolved_scene)}, {"solver", solver_identity}});
}

std::string case_id(const json& resolved_scene, const std::string& solver_identity) {
  return sha256_hex(case_key_text(resolved_scene, solver_identity));
}

bool needs_bed(const json& s) { return s.contains("powder") && s["powder"].value("method", "") != "file"; }

json bed_inputs(const json& s) {
  // What `lpbf bed` reads: the powder population, its deposition method and seed, and the tile.
  return json{{"powder", normalized(s.at("powder"))}, {"domain", normalized(s.at("domain"))}};
}

std::string bed_id(const json& s, const std::string& solver_identity) {
  if (!needs_bed(s)) return {};
  return sha256_hex(io::canonical_dump(json{{"bed", bed_inputs(s)}, {"solver", solver_identity}}));
}

}  // namespace lpbf::campaign
