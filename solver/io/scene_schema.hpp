#pragma once
// The scene-file contract (docs/design.md "Scene file"): every key, its type, default, bounds.
// One table, so that parsing, `--set`, campaign factors and error hints agree on what exists.
// Adding a key: one row in scene_schema.cpp.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpbf::io {

enum class KeyType {
  Number,       // double
  Integer,      // int64
  Boolean,
  String,       // optionally restricted to `choices`
  NumberList,   // [x, y, ...]; `length` > 0 fixes the count
  StringList,   // e.g. physics.enable
  PointList,    // [[x, y], ...] polyline
};

struct SceneKey {
  std::string key;                 // dotted: "laser.power_W"
  KeyType type;
  nlohmann::json default_value;    // null: "unset" (e.g. a material property left temperature-dependent)
  std::optional<double> min{};     // numeric bounds (applied to every element of a list)
  std::optional<double> max{};
  bool min_exclusive = false;
  std::vector<std::string> choices{};  // allowed strings (String / StringList)
  int length = 0;                  // fixed list length (NumberList), 0 = any
  std::string doc{};               // one line: meaning and unit
};

const std::vector<SceneKey>& scene_schema();
const SceneKey* find_scene_key(std::string_view dotted);

// Tables that are optional as a whole: absent means "no such thing in the scene"
// (no [powder] = bare plate). Their keys get defaults only when the table is present.
bool is_optional_table(std::string_view table);

// The closest known key by edit distance (for "did you mean" hints), or "" if none is close.
std::string closest_scene_key(std::string_view unknown);

}  // namespace lpbf::io
