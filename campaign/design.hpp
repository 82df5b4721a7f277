#pragma once
// Design files (DESIGN.md "Design file"): the base scene, factors over dotted scene keys, the
// sampler, constraints and the execution/failure policy. Parsing validates everything against
// the scene key table before anything is run or stored; errors name file:line and the key.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/expr.hpp"

namespace lpbf::campaign {

enum class Sampler { Grid, List, Lhs, Sobol, Oat };

// A design with more points than this is refused before any is generated ([sampling] max_points).
inline constexpr std::int64_t kDefaultMaxPoints = 1'000'000;
inline constexpr std::int64_t kLargestMaxPoints = 2'147'483'647;  // point numbers are int
enum class FailurePolicy { Abort, Retry, Continue };

const char* sampler_name(Sampler s);
const char* policy_name(FailurePolicy p);

struct Factor {
  std::string key;                      // dotted scene key
  std::string origin;                   // "design.toml:12" for messages
  std::vector<nlohmann::json> levels;   // given levels (already type-checked), may be empty
  bool has_range = false;
  double lo = 0.0, hi = 0.0;
  bool log_scale = false;
  std::int64_t count = 0;               // grid/oat points across a range (0: not given)
  std::optional<nlohmann::json> centre; // oat centre
  bool integer = false;                 // the scene key is an integer (values are rounded)
};

struct Constraint {
  std::string name;
  std::string text;
  std::string origin;
  Expr expr;
  std::optional<double> min, max;
};

struct Execution {
  int jobs = 0;                          // 0: not set (CLI or 1)
  double timeout_s = 0.0;                // 0: no limit
  int retries = 0;
  FailurePolicy policy = FailurePolicy::Continue;
  std::vector<std::string> solver;       // command prefix; empty: LPBF_SOLVER or the lpbf binary
  int threads_per_case = 0;              // 0: cores / jobs
};

struct Design {
  std::filesystem::path file;
  std::string text;                      // the design file as written
  std::string name;
  std::string description;
  std::filesystem::path scene_file;
  std::vector<std::string> scene_sets;   // [campaign] set = ["key=value", ...]
  nlohmann::json base_scene;             // resolved base scene (sets applied)
  std::vector<Factor> factors;
  Sampler sampler = Sampler::Grid;
  std::int64_t samples = 0;
  std::int64_t max_points = kDefaultMaxPoints;  // [sampling] max_points: more points are refused
  std::uint64_t seed = 0;
  bool scramble = false;
  std::filesystem::path points_csv;      // list sampler: extra points from CSV
  std::vector<Constraint> constraints;
  Execution exec;

  // The design as a design file (absolute paths): parse_design(to_toml(), file) gives the same
  // points. The provenance text of a design built in memory.
  std::string to_toml() const;
};

// Throws lpbf::Error naming file:line for every problem (unknown key, bad value, missing scene...).
Design load_design(const std::filesystem::path& file);
// The same from text; `file` names it in messages and anchors the relative scene path.
Design parse_design(std::string_view text, const std::filesystem::path& file);

// A list design built in memory (the accuracy study, calibration): the factors zip their levels,
// which are checked against the scene schema as a file's would be. `file` names the design in
// messages and records; nothing is written there. Its text is to_toml().
struct DesignHead {
  std::filesystem::path file;
  std::string name, description;
  std::filesystem::path scene_file;
  std::vector<std::string> sets;         // base-scene overrides "key=value"
};
struct ListFactor {
  std::string key;
  std::vector<nlohmann::json> levels;
};
Design list_design(const DesignHead& head, const std::vector<ListFactor>& factors, const Execution& exec);

// Points the sampler generates from the design alone (oat: an upper bound; list: without the
// points file), with `samples` for lhs/sobol. Floating point, so a product of counts cannot wrap.
double design_point_count(const Design& d, double samples);
// Throws lpbf::Error "<where>: ... would have N points, above the limit of M ..." when
// `points` exceeds d.max_points.
void check_point_count(const Design& d, double points, const std::string& where);

// A design point: dotted key -> value, already type-coerced by the scene schema.
using Point = nlohmann::json;

// Points from a CSV file (header: dotted keys). Errors name file:line:column.
std::vector<Point> read_points_csv(const std::filesystem::path& file);

}  // namespace lpbf::campaign
