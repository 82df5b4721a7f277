#pragma once
// The scene-file contract (docs/design.md "Scene file"): every key, its type, default, bounds.
// One table, so that parsing, `--set`, campaign factors and error hints agree on what exists.
// Adding a key: one row in scene_schema.cpp, or in its module's spec (ModuleSpec::parameters).
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/core/scene_key.hpp"

namespace lpbf::io {

using core::KeyType;
using core::SceneKey;

const std::vector<SceneKey>& scene_schema();
const SceneKey* find_scene_key(std::string_view dotted);

// Tables that are optional as a whole: absent means "no such thing in the scene"
// (no [powder] = bare plate). Their keys get defaults only when the table is present.
bool is_optional_table(std::string_view table);

// The closest known key by edit distance (for "did you mean" hints), or "" if none is close.
std::string closest_scene_key(std::string_view unknown);

}  // namespace lpbf::io
