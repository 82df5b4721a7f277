#include "campaign/sampling.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include <boost/random/sobol.hpp>
#include <fmt/format.h>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

using nlohmann::json;

namespace {

// 53 random bits -> [0, 1).
double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// Uniform integer in [0, n) without modulo bias (rejection of the short top range).
std::uint64_t below(std::mt19937_64& g, std::uint64_t n) {
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t x;
  do x = g();
  while (x >= limit);
  return x % n;
}

// SplitMix64 finaliser: decorrelates seeds that differ in a few bits (seed, seed + batch).
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

json as_value(const Factor& f, double x) {
  if (f.integer) return static_cast<long long>(std::llround(x));
  return generated_level(x);
}

std::vector<json> factor_levels(const Factor& f, std::int64_t default_count) {
  if (!f.levels.empty()) return f.levels;
  std::vector<json> out;
  for (double x : range_levels(f, f.count > 0 ? f.count : default_count)) out.push_back(as_value(f, x));
  return out;
}

std::vector<Point> grid(const Design& d) {
  std::vector<std::vector<json>> levels;
  std::size_t total = 1;
  for (const auto& f : d.factors) {
    levels.push_back(factor_levels(f, 0));
    total *= levels.back().size();
  }
  std::vector<Point> out;
  out.reserve(total);
  // First factor outermost, last factor fastest: the order a person reads a table in.
  std::vector<std::size_t> idx(d.factors.size(), 0);
  for (std::size_t n = 0; n < total; ++n) {
    Point p = json::object();
    for (std::size_t i = 0; i < d.factors.size(); ++i) p[d.factors[i].key] = levels[i][idx[i]];
    out.push_back(std::move(p));
    for (std::size_t i = d.factors.size(); i-- > 0;) {
      if (++idx[i] < levels[i].size()) break;
      idx[i] = 0;
    }
  }
  return out;
}

std::vector<Point> list(const Design& d) {
  std::vector<Point> out;
  if (!d.factors.empty())
    for (std::size_t n = 0; n < d.factors.front().levels.size(); ++n) {
      Point p = json::object();
      for (const auto& f : d.factors) p[f.key] = f.levels[n];
      out.push_back(std::move(p));
    }
  if (!d.points_csv.empty()) {
    auto more = points_from_csv(d, d.points_csv);
    check_point_count(d, static_cast<double>(out.size() + more.size()), d.file.string());
    out.insert(out.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  }
  return out;
}

// Latin hypercube: each factor's [0,1) is cut into n strata, every stratum holds exactly one
// point (a random permutation per factor), the position inside the stratum is uniform.
std::vector<Point> lhs(const Design& d, std::int64_t n, int batch) {
  std::mt19937_64 g(mix(d.seed ^ mix(static_cast<std::uint64_t>(batch))));
  std::vector<Point> out(static_cast<std::size_t>(n), json::object());
  for (const auto& f : d.factors) {
    std::vector<std::uint64_t> perm(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    for (std::size_t i = perm.size(); i > 1; --i) std::swap(perm[i - 1], perm[below(g, i)]);
    for (std::size_t i = 0; i < perm.size(); ++i)
      out[i][f.key] = value_at(f, (static_cast<double>(perm[i]) + unit(g)) / static_cast<double>(n));
  }
  return out;
}

// Sobol' points x_0 = 0, x_1, x_2, ... (Joe-Kuo direction numbers, Gray-code order, from
// Boost.Random, which starts at x_1; the origin is prepended so that the first 2^k points form a
// net: exactly one point in every elementary interval of volume 2^-k). Unscrambled by default;
// with scramble = true a random digital shift (one random 64-bit XOR mask per dimension, from the
// seed) is applied, which keeps the net property. This is not Owen scrambling.
std::vector<Point> sobol(const Design& d, std::int64_t n, std::uint64_t offset) {
  const std::size_t dim = d.factors.size();
  boost::random::sobol gen(dim);
  if (offset > 0) gen.seed(offset - 1);  // the next output is x_offset
  std::vector<std::uint64_t> shift(dim, 0);
  if (d.scramble) {
    std::mt19937_64 g(mix(d.seed));
    for (auto& s : shift) s = g();
  }
  std::vector<Point> out;
  for (std::int64_t i = 0; i < n; ++i) {
    const bool origin = offset == 0 && i == 0;
    Point p = json::object();
    for (std::size_t k = 0; k < dim; ++k) {
      const std::uint64_t x = (origin ? 0 : static_cast<std::uint64_t>(gen())) ^ shift[k];
      p[d.factors[k].key] = value_at(d.factors[k], static_cast<double>(x >> 11) * 0x1.0p-53);
    }
    out.push_back(std::move(p));
  }
  return out;
}

json centre_of(const Factor& f, const std::vector<json>& levels) {
  if (f.centre) return *f.centre;
  if (f.has_range) return as_value(f, f.log_scale ? std::sqrt(f.lo * f.hi) : 0.5 * (f.lo + f.hi));
  return levels[(levels.size() - 1) / 2];
}

// One at a time: the centre, then each factor stepped through its levels with the others at
// their centre values (Dakota's centered parameter study; a range without count gives 3 levels).
std::vector<Point> oat(const Design& d) {
  Point centre = json::object();
  std::vector<std::vector<json>> levels;
  for (const auto& f : d.factors) {
    levels.push_back(factor_levels(f, 3));
    centre[f.key] = centre_of(f, levels.back());
  }
  std::vector<Point> out{centre};
  for (std::size_t i = 0; i < d.factors.size(); ++i)
    for (const auto& v : levels[i]) {
      if (v == centre[d.factors[i].key]) continue;
      Point p = centre;
      p[d.factors[i].key] = v;
      out.push_back(std::move(p));
    }
  return out;
}

}  // namespace

double generated_level(double x) {
  if (!std::isfinite(x) || x == 0.0) return x;
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", x);
  return std::strtod(text, nullptr);
}

std::vector<double> range_levels(const Factor& f, std::int64_t count) {
  std::vector<double> out;
  if (count == 1) return {generated_level(f.log_scale ? std::sqrt(f.lo * f.hi) : 0.5 * (f.lo + f.hi))};
  for (std::int64_t i = 0; i < count; ++i) {
    const double t = static_cast<double>(i) / (count - 1);
    // End points exactly as written (no round-off on lo + (hi - lo) * 1).
    const double x = i == 0 ? f.lo : i == count - 1 ? f.hi
                   : f.log_scale ? std::exp(std::log(f.lo) + t * (std::log(f.hi) - std::log(f.lo)))
                                 : f.lo + t * (f.hi - f.lo);
    out.push_back(generated_level(x));
  }
  return out;
}

json value_at(const Factor& f, double u) {
  if (!f.has_range) {
    const auto n = f.levels.size();
    return f.levels[std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)))];
  }
  const double x = f.log_scale ? std::exp(std::log(f.lo) + u * (std::log(f.hi) - std::log(f.lo))) : f.lo + u * (f.hi - f.lo);
  return as_value(f, x);
}

std::vector<Point> points_from_csv(const Design& d, const std::filesystem::path& csv) {
  auto points = read_points_csv(csv);
  check_point_count(d, static_cast<double>(points.size()), csv.string());
  // A missing column would silently take the base scene's value for every point of the file.
  std::vector<std::string> missing;
  for (const auto& f : d.factors)
    if (!points.front().contains(f.key)) missing.push_back(f.key);
  if (!missing.empty())
    throw Error(fmt::format("{}: no column for factor{} {} of design {}; give every factor a column (header: dotted scene keys)",
                            csv.string(), missing.size() > 1 ? "s" : "", fmt::join(missing, ", "), d.file.filename().string()));
  return points;
}

std::vector<Point> sample_points(const Design& d, int batch, std::uint64_t offset, int samples) {
  const std::int64_t n = samples > 0 ? samples : d.samples;
  check_point_count(d, design_point_count(d, static_cast<double>(n)), d.file.string());
  switch (d.sampler) {
    case Sampler::Grid: return grid(d);
    case Sampler::List: return list(d);
    case Sampler::Lhs: return lhs(d, n, batch);
    case Sampler::Sobol: return sobol(d, n, offset);
    case Sampler::Oat: return oat(d);
  }
  throw Error("unknown sampler");
}

}  // namespace lpbf::campaign
