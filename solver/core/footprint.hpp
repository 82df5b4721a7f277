#pragma once
// The resolved domain's extent. Melt that flow or recoil carries outside it (spatter, melt run off
// a truncated side) has left the part: the melt-pool metrics count it as ejected, not as pool.
#include <limits>

namespace lpbf::core {

struct Footprint {
  double x_lo = -std::numeric_limits<double>::infinity(), x_hi = std::numeric_limits<double>::infinity();
  double y_lo = -std::numeric_limits<double>::infinity(), y_hi = std::numeric_limits<double>::infinity();
  double z_lo = -std::numeric_limits<double>::infinity();   // below the resolved plate's bottom
  bool contains(double x, double y, double z) const {
    return x >= x_lo && x <= x_hi && y >= y_lo && y <= y_hi && z >= z_lo;
  }
  // Out by margin_m on every bounded side: what lies beyond it is out of reach of the domain's
  // particles for a kernel support of margin_m.
  Footprint grown(double margin_m) const {
    return {x_lo - margin_m, x_hi + margin_m, y_lo - margin_m, y_hi + margin_m, z_lo - margin_m};
  }
};

}  // namespace lpbf::core
