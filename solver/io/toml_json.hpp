#pragma once
// TOML value -> JSON value, shared by the scene loader and the campaign's design reader.
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

namespace lpbf::io {

// Integers stay integers, floats floats; tables and arrays recurse; dates/times become null
// (they are not scene or design values).
nlohmann::json toml_to_json(const toml::node& n);

}  // namespace lpbf::io
