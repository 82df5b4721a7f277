#pragma once
// Samplers: design factors -> points (dotted key -> value). Deterministic from the design's seed:
// the random streams are std::mt19937_64 words mapped by our own code (the standard fixes the
// engine's output but not std::uniform_real_distribution's), so every platform gets the same design.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "campaign/design.hpp"

namespace lpbf::campaign {

// Points of one batch. `batch` = 0 is the design itself; `campaign extend` adds batches:
// lhs draws a new independent Latin hypercube per batch (seed mixed with the batch number),
// sobol continues the sequence after `offset` points, grid/list/oat re-expand the design.
// `samples` overrides [sampling] samples (0: the design's).
std::vector<Point> sample_points(const Design& d, int batch = 0, std::uint64_t offset = 0, int samples = 0);

// Points read from a CSV file for design `d`: every factor of the design must have a column, and
// the file is held to the design's point limit. Throws lpbf::Error naming the file otherwise.
std::vector<Point> points_from_csv(const Design& d, const std::filesystem::path& csv);

// A computed factor value rounded to 12 significant digits, so lo + t (hi - lo) lands on the
// number a person would write (1.2, not 1.2000000000000002): the case id hashes this value and
// `WHERE speed_m_per_s = 1.2` or `levels = [1.2]` in another design must meet it.
double generated_level(double x);

// Evenly spaced values over a factor's range (log-spaced with scale = "log").
std::vector<double> range_levels(const Factor& f, std::int64_t count);

// Unit coordinate u in [0, 1) -> factor value (continuous range, or one of the levels); range
// values go through generated_level.
nlohmann::json value_at(const Factor& f, double u);

}  // namespace lpbf::campaign
