// The resolved scenes of designs/quickstart.toml pinned by content: the SHA-256 of the canonical
// JSON a case key is built from (campaign/identity.hpp, without the solver identity), for three
// points whose generated speed level prints the same at 12 and 17 significant digits. A refactor
// that changes a default, a key or the scene schema's coercion changes a hash here. Keys added
// to the schema since the pin are checked to hold their defaults and left out of the hash, so
// the pin keeps guarding everything else.
#include <filesystem>
#include <string>

#include <fmt/core.h>
#include <gtest/gtest.h>

#include "campaign/design.hpp"
#include "campaign/identity.hpp"
#include "campaign/plan.hpp"
#include "campaign/sampling.hpp"
#include "solver/base/sha256.hpp"
#include "solver/io/scene.hpp"

using namespace lpbf::campaign;
using lpbf::sha256_hex;

namespace {

// {table, key, default}: opt-in features added after the pin; at their defaults they change nothing.
struct AddedKey {
  const char* table;
  const char* key;
  nlohmann::json default_value;
};
const AddedKey kAddedSinceThePin[] = {
    {"numerics", "conduction_integrator", "explicit"},
    {"numerics", "rkl2_max_stages", 16},
    {"numerics", "rkl2_max_cooling_K", 100.0},
    {"numerics", "rkl2_front_cooling_K", 25.0},
    {"numerics", "flow_region_updates", "incremental"},
    {"laser", "absorption", "constant"},
    {"laser", "residual_power_fraction", 0.01},
    {"laser", "max_reflections", 50},
    {"laser", "surface_normal", "sph"},
    {"domain", "plate_graded_depth_m", 0.0},
    {"domain", "plate_graded_levels", 3},
    {"domain", "plate_graded_layer_cells", 4},
    {"surface_tension", "sigma_N_per_m", 1.389},
    {"surface_tension", "dsigma_dT_N_per_m_K", -9.017e-4},
    {"surface_tension", "reference_K", 1933.15},
    {"surface_tension", "contact_angle_deg", nullptr},
    {"surface_tension", "balanced_force", false},
    {"surface_tension", "particle_shifting", false},
};

std::string scene_hash(nlohmann::json resolved) {
  for (const auto& k : kAddedSinceThePin) {
    EXPECT_EQ(resolved.at(k.table).at(k.key), k.default_value) << k.table << "." << k.key;
    resolved.at(k.table).erase(k.key);
    if (resolved.at(k.table).empty()) resolved.erase(k.table);   // a table added whole
  }
  return sha256_hex(lpbf::io::canonical_dump(normalized(resolved)));
}

}  // namespace

TEST(QuickstartPins, ThreeResolvedScenesHashAsBeforeTheSolverLayersMoved) {
  const auto d = load_design(std::filesystem::path(LPBF_SOURCE_DIR) / "designs" / "quickstart.toml");
  const auto cases = plan_cases(d, sample_points(d), "pin", "quickstart.toml");
  struct Pin {
    double power_W, speed_m_per_s;
    const char* sha256;
  };
  const Pin pins[] = {
      {100.0, 0.4, "d1993e261385e0861044574c239c94e24b8a3d3ed694126717cb7e63f59fe10b"},
      {150.0, 0.8, "06666c9ad757c6f07292d9e1eedd30fce31938721b9f0e36ecca34b97e06bc78"},
      {200.0, 1.6, "ac0ff59eb5bafb4e0b529c7b0c12e5977ed7320939c086b10ebe0e387630a8d8"},
  };
  for (const auto& pin : pins) {
    int found = 0;
    for (const auto& c : cases) {
      const double P = c.scene["laser"]["power_W"].get<double>(), v = c.scene["laser"]["speed_m_per_s"].get<double>();
      if (P != pin.power_W || fmt::format("{:.12g}", v) != fmt::format("{:.12g}", pin.speed_m_per_s)) continue;
      ++found;
      // The level is exactly the printed decimal, so rounding levels to 12 digits keeps this scene.
      EXPECT_EQ(v, pin.speed_m_per_s) << fmt::format("{:.17g}", v);
      EXPECT_EQ(scene_hash(c.scene), pin.sha256) << "P = " << P << " W, v = " << v << " m/s";
    }
    EXPECT_EQ(found, 1) << "P = " << pin.power_W << " W, v = " << pin.speed_m_per_s << " m/s";
  }
}
