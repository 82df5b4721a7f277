#include "campaign/calibrate/units.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::calibrate {

namespace {

const std::vector<Unit>& unit_table() {
  static const std::vector<Unit> table = [] {
    std::vector<Unit> t = {
        {"m", "length", 1.0},           {"mm", "length", 1e-3},          {"um", "length", 1e-6},
        {"nm", "length", 1e-9},         {"m_per_s", "speed", 1.0},       {"m_s", "speed", 1.0},
        {"mm_per_s", "speed", 1e-3},    {"mm_s", "speed", 1e-3},         {"W", "power", 1.0},
        {"kW", "power", 1e3},           {"K", "temperature", 1.0},       {"s", "time", 1.0},
        {"ms", "time", 1e-3},           {"us", "time", 1e-6},            {"K_per_s", "cooling rate", 1.0},
        {"K_s", "cooling rate", 1.0},   {"J", "energy", 1.0},            {"J_per_m3", "energy density", 1.0},
        {"J_mm3", "energy density", 1e9}, {"m3", "volume", 1.0},         {"mm3", "volume", 1e-9},
        {"um3", "volume", 1e-18},       {"m2", "area", 1.0},             {"um2", "area", 1e-12},
        {"W_per_mK", "conductivity", 1.0}, {"kg_per_m3", "density", 1.0}, {"J_per_kgK", "specific heat", 1.0},
        {"J_per_kg", "specific energy", 1.0},
    };
    // Longest suffix first: "speed_m_per_s" is a speed, not a time in seconds.
    std::stable_sort(t.begin(), t.end(), [](const Unit& a, const Unit& b) { return a.symbol.size() > b.symbol.size(); });
    return t;
  }();
  return table;
}

}  // namespace

std::optional<Unit> unit_of_name(std::string_view name) {
  for (const auto& u : unit_table()) {
    const std::string suffix = "_" + u.symbol;
    if (name.size() > suffix.size() && name.substr(name.size() - suffix.size()) == suffix) return u;
  }
  return std::nullopt;
}

void check_scale(std::string_view from, std::string_view to, double scale, std::string_view origin) {
  const auto a = unit_of_name(from), b = unit_of_name(to);
  if (!a || !b) return;
  if (a->dimension != b->dimension)
    throw Error(fmt::format("{}: unit mismatch: '{}' is a {} ({}) but '{}' is a {} ({})", origin, from, a->dimension,
                            a->symbol, to, b->dimension, b->symbol));
  const double expected = a->to_si / b->to_si;
  if (!(std::abs(scale - expected) <= 1e-9 * std::abs(expected)))
    throw Error(fmt::format("{}: unit mismatch: '{}' is in {} and '{}' in {}, so scale must be {:g}, got {:g}", origin,
                            from, a->symbol, to, b->symbol, expected, scale));
}

}  // namespace lpbf::calibrate
