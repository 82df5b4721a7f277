#pragma once
// One scene key's contract: type, default, bounds, meaning. The scene schema (solver/io) holds the
// general keys; a module declares the keys it owns beside itself (core/module.hpp ModuleSpec).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpbf::core {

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

}  // namespace lpbf::core
