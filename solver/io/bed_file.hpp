#pragma once
// The bed file: the DEM stage's output and the SPH stage's input (docs/design.md "Bed").
//
// HDF5, SI units, plate top at z = 0, tile [0, Lx] x [0, Ly]:
//   /grains/center       N x 3  float64  grain centre [m]
//   /grains/orientation  N x 4  float64  unit quaternion (w, x, y, z), body -> world
//   /grains/semi_axes    N x 3  float64  a, b, c along the body x, y, z [m]
//   /grains/shape_m      N      float64  super-quadric exponent m (>= 2)
//   /grains/id           N      int64    grain id (unique, stable)
// root attributes:
//   format_version (int64, = 1), grain_count (int64), packing_fraction, layer_height_m,
//   max_overlap_rel, domain_size_m (2 doubles), periodic_sides (int64 0/1),
//   density_kg_per_m3, seed (int64), method (string: rain | rake | file)
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lpbf::io {

struct Bed {
  std::vector<std::array<double, 3>> center_m;
  std::vector<std::array<double, 4>> orientation;  // (w, x, y, z), body -> world
  std::vector<std::array<double, 3>> semi_axes_m;
  std::vector<double> shape_m;
  std::vector<std::int64_t> id;

  std::array<double, 2> domain_size_m{};  // tile extent in x, y
  bool periodic_sides = false;            // grains wrap across x and y (else side walls)
  double density_kg_per_m3 = 0;           // grain density used by the DEM

  // Summary of the layer (what `lpbf bed` prints).
  double layer_height_m = 0;
  double packing_fraction = 0;  // grain volume inside [0, layer_height] / (tile area x layer height)
  double max_overlap_rel = 0;   // largest pair/plate overlap / equivalent radius of the smaller grain
  std::int64_t seed = 0;
  std::string method;

  std::size_t size() const { return center_m.size(); }
};

constexpr std::int64_t kBedFormatVersion = 1;

// Throws lpbf::Error naming the file and what failed.
void write_bed(const std::filesystem::path& path, const Bed& bed);

// Throws lpbf::Error naming the file, the dataset or attribute, and what was expected
// (missing, wrong shape, non-finite, non-unit quaternion, m < 2, duplicate id, ...).
Bed read_bed(const std::filesystem::path& path);

// The checks read_bed applies, for beds built in memory; `origin` prefixes messages.
void check_bed(const Bed& bed, const std::string& origin);

}  // namespace lpbf::io
