#pragma once
// A resolved scene (JSON) written back as a TOML scene file, so every case directory holds the
// exact scene the solver ran: `lpbf solve case/scene.toml` reproduces the case by hand.
// Null values (unset, temperature-dependent properties) are omitted: that is their default.
#include <string>

#include <nlohmann/json.hpp>

namespace lpbf::campaign {

std::string scene_to_toml(const nlohmann::json& resolved_scene);

}  // namespace lpbf::campaign
