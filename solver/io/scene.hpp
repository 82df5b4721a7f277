#pragma once
// Scene files (TOML) -> the resolved scene: a JSON object holding every schema key with its
// value (defaults filled in, overrides applied, validated). The resolved JSON is what a case
// is: the campaign hashes its canonical dump, the solver builds its typed Scene from it.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpbf::io {

// Parse `file`, apply `overrides` ("key=value", value in TOML syntax, bare words taken as
// strings), fill defaults and validate. Throws lpbf::Error naming file:line / key.
nlohmann::json load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// Same from TOML text; `source_name` is used in messages (file name or "<string>").
nlohmann::json load_scene_string(std::string_view toml_text, std::string_view source_name,
                                 const std::vector<std::string>& overrides = {});

// Apply one "key=value" override to a resolved scene and re-validate.
void apply_override(nlohmann::json& resolved, std::string_view assignment);

// Set one dotted key to a JSON value (type-checked against the schema); `origin` names the
// source in error messages ("--set", "design.toml:12", ...).
void set_scene_value(nlohmann::json& resolved, std::string_view dotted, const nlohmann::json& value,
                     std::string_view origin);

// Cross-key checks (spacing vs grain size, solidus < liquidus, ...). Throws lpbf::Error.
void validate_scene(const nlohmann::json& resolved);

// Read one dotted key from a resolved scene (throws if absent).
const nlohmann::json& scene_value(const nlohmann::json& resolved, std::string_view dotted);
bool has_scene_value(const nlohmann::json& resolved, std::string_view dotted);

// Deterministic text for hashing: sorted keys, shortest round-trip floats (nlohmann's dump
// of an object with std::map ordering and %.17g-equivalent doubles).
std::string canonical_dump(const nlohmann::json& resolved);

}  // namespace lpbf::io
