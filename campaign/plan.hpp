#pragma once
// Design -> cases: every point applied to the base scene (type- and range-checked by the scene
// schema, cross-checked by validate_scene), filtered by the constraints, then content-addressed.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/design.hpp"

namespace lpbf::campaign {

struct PlannedCase {
  Point values;                  // the point as sampled
  std::string origin;            // where it came from, for messages
  nlohmann::json scene;          // resolved scene of the case
  std::string case_id;           // "" when dropped
  std::string key_text;          // canonical JSON that was hashed
  std::string bed_id;            // "" without a generated bed
  std::string dropped_by;        // constraint name, or ""
};

std::vector<PlannedCase> plan_cases(const Design& d, const std::vector<Point>& points, const std::string& solver_identity,
                                    const std::string& origin_prefix);

}  // namespace lpbf::campaign
