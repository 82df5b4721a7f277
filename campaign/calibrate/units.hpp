#pragma once
// Units read from name suffixes, the project's convention for columns and keys (power_W,
// scan_speed_mm_s, melt_pool_width_um, laser.speed_m_per_s, melt_pool.width_m). A calibration
// maps a data column onto a scene key or summary quantity with an explicit `scale`; when both
// names carry a unit, the scale must be the conversion between them, which catches a forgotten
// or wrong conversion (um read as m) before any solver runs.
#include <optional>
#include <string>
#include <string_view>

namespace lpbf::calibrate {

struct Unit {
  std::string symbol;     // as written in the name: "um", "mm_s", "m_per_s"
  std::string dimension;  // "length", "speed", "power", ...
  double to_si = 1.0;     // value in SI = value * to_si
};

// The unit named by the name's suffix (longest known suffix after '_'), or nullopt.
std::optional<Unit> unit_of_name(std::string_view name);

// Throws lpbf::Error (prefixed by `origin`) if `from` and `to` both carry units and
// `scale` is not the conversion factor between them (relative tolerance 1e-9), or their
// dimensions differ. Names without a unit suffix are not checked.
void check_scale(std::string_view from, std::string_view to, double scale, std::string_view origin);

}  // namespace lpbf::calibrate
