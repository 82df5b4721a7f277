#pragma once
// Grain populations from the scene's [powder] table: sizes, shapes and orientations drawn
// from uniform distributions over the given ranges, deterministic from the seed.
//
// Size: the diameter d (uniform by number in powder.diameter_m) is the extent along the body
// x axis, a = d/2; b = a (b/a), c = a (c/a) with b/a and c/a drawn independently from
// powder.aspect. Shape: m uniform in powder.shape_m. Orientation: uniform on SO(3)
// (Shoemake 1992). Random numbers: mt19937_64 (fixed by the C++ standard) mapped to [0, 1)
// by its top 53 bits, so a seed gives the same grains with any compiler.
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "solver/dem/superquadric.hpp"

namespace lpbf::dem {

struct PowderSpec {
  double diameter_min_m = 35e-6, diameter_max_m = 40e-6;
  double shape_min = 2.5, shape_max = 3.0;
  double aspect_min = 1.0, aspect_max = 1.0;
};

struct SampledGrain {
  Superquadric shape;
  Eigen::Quaterniond orientation;
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  Eigen::Quaterniond rotation();

 private:
  std::mt19937_64 gen_;
};

SampledGrain sample_grain(const PowderSpec& spec, Rng& rng);

// Mean grain volume of the population (closed form in d, quadrature in m and aspect).
double mean_grain_volume(const PowderSpec& spec);

}  // namespace lpbf::dem
