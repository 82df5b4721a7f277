#pragma once
// Content addresses: a case is the fully resolved scene plus the solver identity; a bed is the
// part of the scene a DEM bed depends on (powder.*, domain.*) plus the solver identity.
// Both are SHA-256 over canonical JSON (sorted keys, shortest round-trip doubles, -0 -> 0),
// so key order and float spelling in the TOML never change an id.
#include <string>

#include <nlohmann/json.hpp>

namespace lpbf::campaign {

// Copy of `j` with every -0.0 turned into 0.0 (the only double with two spellings).
nlohmann::json normalized(const nlohmann::json& j);

// The exact text that is hashed for a case (stored in the database beside the id).
std::string case_key_text(const nlohmann::json& resolved_scene, const std::string& solver_identity);
std::string case_id(const nlohmann::json& resolved_scene, const std::string& solver_identity);

// Scenes without a generated bed (bare plate, or powder.method = "file") have no bed id: "".
bool needs_bed(const nlohmann::json& resolved_scene);
nlohmann::json bed_inputs(const nlohmann::json& resolved_scene);
std::string bed_id(const nlohmann::json& resolved_scene, const std::string& solver_identity);

}  // namespace lpbf::campaign
