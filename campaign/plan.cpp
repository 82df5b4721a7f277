#include "campaign/plan.hpp"

#include <cmath>

#include <fmt/core.h>

#include "campaign/identity.hpp"
#include "solver/base/sha256.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"

namespace lpbf::campaign {

std::vector<PlannedCase> plan_cases(const Design& d, const std::vector<Point>& points, const std::string& solver_identity,
                                    const std::string& origin_prefix) {
  std::vector<PlannedCase> out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    PlannedCase c;
    c.values = points[i];
    c.origin = fmt::format("{} point {}", origin_prefix, i + 1);
    c.scene = d.base_scene;
    for (const auto& [key, v] : points[i].items()) io::set_scene_value(c.scene, key, v, fmt::format("{} ({})", c.origin, key));
    try {
      io::validate_scene(c.scene);
    } catch (const Error& e) {
      throw Error(fmt::format("{} {}: {}", c.origin, points[i].dump(), e.what()));
    }
    for (const auto& con : d.constraints) {
      const double x = con.expr.eval(c.scene);
      // Dropping the point would hide a broken expression (a division by zero drops them all).
      if (!std::isfinite(x))
        throw Error(fmt::format("{} {}: constraint \"{}\" ({}) is {} there, not a finite number; check the expression and "
                                "the factors' ranges",
                                c.origin, points[i].dump(), con.text, con.origin, x));
      if ((con.min && x < *con.min) || (con.max && x > *con.max)) {
        c.dropped_by = con.name;
        break;
      }
    }
    if (c.dropped_by.empty()) {
      c.key_text = case_key_text(c.scene, solver_identity);
      c.case_id = sha256_hex(c.key_text);
      c.bed_id = bed_id(c.scene, solver_identity);
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace lpbf::campaign
