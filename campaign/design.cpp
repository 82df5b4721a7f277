#include "campaign/design.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <fmt/core.h>
#include <toml++/toml.h>

#include "solver/base/error.hpp"
#include "solver/base/printable.hpp"
#include "solver/base/spelling.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/scene_schema.hpp"
#include "solver/io/text_file.hpp"
#include "solver/base/toml_reader.hpp"
#include "solver/io/toml_json.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;
using nlohmann::json;

const char* sampler_name(Sampler s) {
  switch (s) {
    case Sampler::Grid: return "grid";
    case Sampler::List: return "list";
    case Sampler::Lhs: return "lhs";
    case Sampler::Sobol: return "sobol";
    case Sampler::Oat: return "oat";
  }
  return "?";
}

const char* policy_name(FailurePolicy p) {
  switch (p) {
    case FailurePolicy::Abort: return "abort";
    case FailurePolicy::Retry: return "retry";
    case FailurePolicy::Continue: return "continue";
  }
  return "?";
}

namespace {

// Keys allowed in each design table (anything else is a typo we report with a hint).
const std::map<std::string, std::vector<std::string>>& design_keys() {
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"campaign", {"name", "scene", "description", "set"}},
      {"factor", {"key", "levels", "range", "count", "scale", "centre"}},
      {"sampling", {"method", "samples", "seed", "scramble", "points", "max_points"}},
      {"constraint", {"name", "expr", "min", "max"}},
      {"execution", {"jobs", "timeout_s", "retries", "on_failure", "solver", "threads_per_case"}},
  };
  return keys;
}


class Reader {
 public:
  Reader(const fs::path& file) : file_(file.string()) {}

  std::string at(const toml::node& n) const { return toml_where(file_, n.source()); }

  void check_keys(const toml::table& t, const std::string& table) const {
    check_known_keys(t, design_keys().at(table), file_, "", fmt::format(" in [{}]", table));
  }

  std::string string(const toml::table& t, const char* key, const std::string& table, std::string fallback = {}) const {
    const auto* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_string()) throw Error(fmt::format("{}: [{}] {} expects a string", at(*n), table, key));
    return n->as_string()->get();
  }

  double number(const toml::table& t, const char* key, const std::string& table, double fallback) const {
    const auto* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_number()) throw Error(fmt::format("{}: [{}] {} expects a number", at(*n), table, key));
    return n->value<double>().value();
  }

  long long integer(const toml::table& t, const char* key, const std::string& table, long long fallback, long long min) const {
    const auto* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_integer()) throw Error(fmt::format("{}: [{}] {} expects an integer", at(*n), table, key));
    const long long v = n->as_integer()->get();
    if (v < min) throw Error(fmt::format("{}: [{}] {} = {} must be >= {}", at(*n), table, key, v, min));
    return v;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

// Type-check one factor value against the schema by setting it on the base scene.
json checked_value(const json& base, const std::string& key, const json& v, const std::string& origin) {
  json scene = base;
  io::set_scene_value(scene, key, v, origin);
  return io::scene_value(scene, key);
}

Factor parse_factor(const toml::table& t, const Reader& r, const json& base) {
  r.check_keys(t, "factor");
  Factor f;
  f.origin = r.at(t);
  const auto* keyn = t.get("key");
  if (!keyn) throw Error(fmt::format("{}: [[factor]] needs key = \"table.name\" (a dotted scene key)", f.origin));
  f.origin = r.at(*keyn);
  f.key = r.string(t, "key", "factor");
  const auto* sk = io::find_scene_key(f.key);
  if (!sk) {
    const auto hint = io::closest_scene_key(f.key);
    throw Error(fmt::format("{}: factor key '{}' is not a scene key{}", f.origin, f.key,
                            did_you_mean(hint)));
  }
  f.integer = sk->type == io::KeyType::Integer;
  const bool numeric = sk->type == io::KeyType::Number || f.integer;
  if (const auto* n = t.get("levels")) {
    const auto* arr = n->as_array();
    if (!arr) throw Error(fmt::format("{}: factor {}: levels expects an array", r.at(*n), f.key));
    if (arr->empty()) throw Error(fmt::format("{}: factor {}: levels is empty: give at least one value", r.at(*n), f.key));
    for (const auto& e : *arr) f.levels.push_back(checked_value(base, f.key, io::toml_to_json(e), r.at(e.source().begin.line ? e : *n)));
  }
  if (const auto* n = t.get("range")) {
    const auto* arr = n->as_array();
    if (!numeric) throw Error(fmt::format("{}: factor {}: range needs a numeric key; use levels", r.at(*n), f.key));
    if (!arr || arr->size() != 2 || !(*arr)[0].is_number() || !(*arr)[1].is_number())
      throw Error(fmt::format("{}: factor {}: range expects [low, high]", r.at(*n), f.key));
    f.has_range = true;
    f.lo = (*arr)[0].value<double>().value();
    f.hi = (*arr)[1].value<double>().value();
    if (!(f.hi > f.lo)) throw Error(fmt::format("{}: factor {}: range [{}, {}] needs low < high", r.at(*n), f.key, f.lo, f.hi));
    // Bounds are checked as values of the key, so a negative power is caught here, not mid-run.
    const json lo = f.integer ? json(static_cast<long long>(std::llround(f.lo))) : json(f.lo);
    const json hi = f.integer ? json(static_cast<long long>(std::llround(f.hi))) : json(f.hi);
    checked_value(base, f.key, lo, r.at(*n));
    checked_value(base, f.key, hi, r.at(*n));
  }
  if (f.has_range == !f.levels.empty())
    throw Error(fmt::format("{}: factor {}: give exactly one of levels = [...] or range = [low, high]", f.origin, f.key));
  f.count = r.integer(t, "count", "factor", 0, 1);
  const auto scale = r.string(t, "scale", "factor", "linear");
  if (scale != "linear" && scale != "log")
    throw Error(fmt::format("{}: factor {}: scale = \"{}\": expected \"linear\" or \"log\"", f.origin, f.key, scale));
  f.log_scale = scale == "log";
  if (f.log_scale && !(f.lo > 0.0)) throw Error(fmt::format("{}: factor {}: scale = \"log\" needs a positive range", f.origin, f.key));
  if (const auto* n = t.get("centre")) f.centre = checked_value(base, f.key, io::toml_to_json(*n), r.at(*n));
  return f;
}

Sampler parse_sampler(const std::string& s, const std::string& origin) {
  if (s == "grid") return Sampler::Grid;
  if (s == "list") return Sampler::List;
  if (s == "lhs") return Sampler::Lhs;
  if (s == "sobol") return Sampler::Sobol;
  if (s == "oat") return Sampler::Oat;
  throw Error(fmt::format("{}: [sampling] method = \"{}\": expected grid, list, lhs, sobol or oat{}", origin, s,
                          did_you_mean(s, {"grid", "list", "lhs", "sobol", "oat"})));
}

void check_sampler_needs(Design& d, const Reader& r, const toml::table& root) {
  const auto origin = root.get("sampling") ? r.at(*root.get("sampling")) : r.file();
  if (d.factors.empty() && !(d.sampler == Sampler::List && !d.points_csv.empty()))
    throw Error(fmt::format("{}: the design has no [[factor]] (add at least one, or a list sampler with points = \"file.csv\")", r.file()));
  for (const auto& f : d.factors) {
    switch (d.sampler) {
      case Sampler::Grid:
        if (f.has_range && f.count < 1)
          throw Error(fmt::format("{}: factor {}: grid sampling over a range needs count = N (or give levels)", f.origin, f.key));
        break;
      case Sampler::List:
        if (f.has_range) throw Error(fmt::format("{}: factor {}: list sampling needs levels, not a range", f.origin, f.key));
        if (f.levels.size() != d.factors.front().levels.size())
          throw Error(fmt::format("{}: factor {}: list sampling zips the factors' levels: {} levels here, {} for {}", f.origin,
                                  f.key, f.levels.size(), d.factors.front().levels.size(), d.factors.front().key));
        break;
      case Sampler::Lhs:
      case Sampler::Sobol:
      case Sampler::Oat:  // a range without count gets 3 points (low, centre, high)
        break;
    }
  }
  if ((d.sampler == Sampler::Lhs || d.sampler == Sampler::Sobol) && d.samples < 1)
    throw Error(fmt::format("{}: [sampling] method = \"{}\" needs samples = N (N >= 1)", origin, sampler_name(d.sampler)));
  check_point_count(d, design_point_count(d, static_cast<double>(d.samples)), origin);
}

// Names are printed in every report and select a campaign on the command line: printable text only.
void check_printable_name(const std::string& name, const std::string& what, const std::string& origin) {
  if (!is_printable(name))
    throw Error(fmt::format("{}: {} = \"{}\" holds a control character or invalid UTF-8; a name is printed in reports and "
                            "typed on command lines, so use printable text",
                            origin, what, printable(name)));
}

// A count in full while it fits 64 bits (so it matches what was written), else like 1e+20.
std::string count_text(double n) { return n < 1e19 ? fmt::format("{:.0f}", n) : fmt::format("{:.3g}", n); }

}  // namespace

double design_point_count(const Design& d, double samples) {
  const auto levels = [](const Factor& f, double fallback) {
    return !f.levels.empty() ? static_cast<double>(f.levels.size()) : f.count > 0 ? static_cast<double>(f.count) : fallback;
  };
  double n = 0.0;
  switch (d.sampler) {
    case Sampler::Grid:
      n = 1.0;
      for (const auto& f : d.factors) n *= levels(f, 0.0);
      break;
    case Sampler::List: n = d.factors.empty() ? 0.0 : static_cast<double>(d.factors.front().levels.size()); break;
    case Sampler::Lhs:
    case Sampler::Sobol: n = samples; break;
    case Sampler::Oat:
      n = 1.0;
      for (const auto& f : d.factors) n += levels(f, 3.0);
      break;
  }
  return n;
}

void check_point_count(const Design& d, double points, const std::string& where) {
  if (!(points <= static_cast<double>(d.max_points)))
    throw Error(fmt::format("{}: campaign '{}' would have {} points, above the limit of {} points per design; nothing was "
                            "generated. Fewer levels, count or samples, or raise [sampling] max_points (at most {})",
                            where, printable(d.name), count_text(points), d.max_points, kLargestMaxPoints));
}

namespace {

void load_base_scene(Design& d) {
  d.base_scene = io::load_scene(d.scene_file, d.scene_sets);
  if (auto* bf = d.base_scene.contains("powder") ? &d.base_scene["powder"]["bed_file"] : nullptr; bf && !bf->get<std::string>().empty()) {
    // A bed file named in the scene is relative to the scene, but cases run elsewhere.
    const fs::path p = bf->get<std::string>();
    if (p.is_relative()) *bf = (d.scene_file.parent_path() / p).lexically_normal().string();
  }
}

// A design file's rules for [execution]: retries only with on_failure = "retry" (at least 1 there).
void normalize_execution(Execution& e) {
  if (e.policy == FailurePolicy::Retry && e.retries == 0) e.retries = 1;
  if (e.policy != FailurePolicy::Retry) e.retries = 0;
}

// A TOML value of a design: floats keep a decimal point, so they read back as floats.
std::string toml_value(const json& v) {
  if (v.is_number_float()) {
    const std::string t = fmt::format("{}", v.get<double>());
    return t.find_first_of(".eEni") == std::string::npos ? t + ".0" : t;
  }
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + toml_value(v[i]);
    return s + "]";
  }
  return v.dump();  // integers, booleans, and strings (JSON string escapes are TOML's)
}

}  // namespace

Design list_design(const DesignHead& head, const std::vector<ListFactor>& factors, const Execution& exec) {
  Design d;
  d.file = fs::absolute(head.file);
  d.name = head.name;
  check_printable_name(d.name, "[campaign] name", d.file.string());
  d.description = head.description;
  d.scene_file = fs::absolute(head.scene_file).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(d.scene_file, ec))
    throw Error(fmt::format("{}: base scene not found{}", d.scene_file.string(), ec ? ": " + ec.message() : std::string{}));
  d.scene_sets = head.sets;
  load_base_scene(d);
  for (const auto& lf : factors) {
    const auto* sk = io::find_scene_key(lf.key);
    if (!sk) throw Error(fmt::format("{}: factor key '{}' is not a scene key", d.file.string(), lf.key));
    if (lf.levels.size() != factors.front().levels.size() || lf.levels.empty())
      throw Error(fmt::format("{}: factor {}: list sampling zips the factors' levels: {} levels here, {} for {}", d.file.string(),
                              lf.key, lf.levels.size(), factors.front().levels.size(), factors.front().key));
    Factor f;
    f.key = lf.key;
    f.origin = d.file.string();
    f.integer = sk->type == io::KeyType::Integer;
    for (const auto& v : lf.levels) f.levels.push_back(checked_value(d.base_scene, f.key, v, f.origin));
    d.factors.push_back(std::move(f));
  }
  d.sampler = Sampler::List;
  d.exec = exec;
  normalize_execution(d.exec);
  check_point_count(d, design_point_count(d, 0.0), d.file.string());
  d.text = d.to_toml();
  return d;
}

std::string Design::to_toml() const {
  std::string t = fmt::format("[campaign]\nname = {}\n", json(name).dump());
  if (!description.empty()) t += fmt::format("description = {}\n", json(description).dump());
  t += fmt::format("scene = {}\n", json(scene_file.string()).dump());
  if (!scene_sets.empty()) t += fmt::format("set = {}\n", toml_value(json(scene_sets)));
  for (const auto& f : factors) {
    t += fmt::format("\n[[factor]]\nkey = {}\n", json(f.key).dump());
    if (!f.levels.empty()) t += fmt::format("levels = {}\n", toml_value(json(f.levels)));
    if (f.has_range) t += fmt::format("range = [{}, {}]\n", toml_value(f.lo), toml_value(f.hi));
    if (f.count) t += fmt::format("count = {}\n", f.count);
    if (f.log_scale) t += "scale = \"log\"\n";
    if (f.centre) t += fmt::format("centre = {}\n", toml_value(*f.centre));
  }
  t += fmt::format("\n[sampling]\nmethod = \"{}\"\n", sampler_name(sampler));
  if (samples) t += fmt::format("samples = {}\n", samples);
  if (seed) t += fmt::format("seed = {}\n", seed);
  if (scramble) t += "scramble = true\n";
  if (!points_csv.empty()) t += fmt::format("points = {}\n", json(points_csv.string()).dump());
  if (max_points != kDefaultMaxPoints) t += fmt::format("max_points = {}\n", max_points);
  for (const auto& c : constraints) {
    t += fmt::format("\n[[constraint]]\nname = {}\nexpr = {}\n", json(c.name).dump(), json(c.text).dump());
    if (c.min) t += fmt::format("min = {}\n", toml_value(*c.min));
    if (c.max) t += fmt::format("max = {}\n", toml_value(*c.max));
  }
  t += "\n[execution]\n";
  if (exec.jobs) t += fmt::format("jobs = {}\n", exec.jobs);
  t += fmt::format("timeout_s = {}\nretries = {}\non_failure = \"{}\"\n", toml_value(exec.timeout_s), exec.retries,
                   policy_name(exec.policy));
  if (!exec.solver.empty()) t += fmt::format("solver = {}\n", toml_value(json(exec.solver)));
  if (exec.threads_per_case) t += fmt::format("threads_per_case = {}\n", exec.threads_per_case);
  return t;
}

Design load_design(const fs::path& file) {
  return parse_design(io::read_text_file(file, "design file"), file);
}

Design parse_design(std::string_view text, const fs::path& file) {
  Design d;
  d.file = fs::absolute(file);
  d.text = std::string(text);
  const Reader r(file);
  const toml::table root = parse_toml(d.text, file.string());
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    std::vector<std::string> tables;
    for (const auto& [t, _] : design_keys()) tables.push_back(t);
    if (!design_keys().count(key))
      throw Error(fmt::format("{}: unknown table [{}]{}", r.at(v), key, did_you_mean(key, tables)));
    const bool array_table = key == "factor" || key == "constraint";
    if (array_table ? !v.is_array_of_tables() : !v.is_table())
      throw Error(fmt::format("{}: '{}' must be written as {}", r.at(v), key, array_table ? "[[" + key + "]]" : "[" + key + "]"));
  }
  const auto* camp = root["campaign"].as_table();
  if (!camp) throw Error(fmt::format("{}: missing [campaign] table (name and scene)", file.string()));
  r.check_keys(*camp, "campaign");
  d.name = r.string(*camp, "name", "campaign");
  if (d.name.empty()) throw Error(fmt::format("{}: [campaign] needs name = \"...\"", r.at(*camp)));
  check_printable_name(d.name, "[campaign] name", r.at(*camp->get("name")));
  d.description = r.string(*camp, "description", "campaign");
  const auto scene_rel = r.string(*camp, "scene", "campaign");
  if (scene_rel.empty()) throw Error(fmt::format("{}: [campaign] needs scene = \"base-scene.toml\"", r.at(*camp)));
  d.scene_file = fs::absolute(d.file.parent_path() / scene_rel).lexically_normal();
  const auto scene_origin = r.at(*camp->get("scene"));
  std::error_code ec;   // a name the file system refuses (too long, ...) is "not found", not a crash
  if (!fs::is_regular_file(d.scene_file, ec))
    throw Error(fmt::format("{}: base scene '{}' not found (looked for {}{})", scene_origin, scene_rel, d.scene_file.string(),
                            ec ? ": " + ec.message() : std::string{}));
  if (const auto* n = camp->get("set")) {
    const auto* arr = n->as_array();
    if (!arr) throw Error(fmt::format("{}: [campaign] set expects [\"key=value\", ...]", r.at(*n)));
    for (const auto& e : *arr) {
      if (!e.is_string()) throw Error(fmt::format("{}: [campaign] set expects strings \"key=value\"", r.at(*n)));
      d.scene_sets.push_back(e.as_string()->get());
    }
  }
  load_base_scene(d);

  if (const auto* fs_ = root["factor"].as_array())
    for (const auto& t : *fs_) {
      d.factors.push_back(parse_factor(*t.as_table(), r, d.base_scene));
      for (std::size_t i = 0; i + 1 < d.factors.size(); ++i)
        if (d.factors[i].key == d.factors.back().key)
          throw Error(fmt::format("{}: factor {} is given twice (first at {})", d.factors.back().origin, d.factors.back().key,
                                  d.factors[i].origin));
    }

  if (const auto* s = root["sampling"].as_table()) {
    r.check_keys(*s, "sampling");
    const auto m = r.string(*s, "method", "sampling", "grid");
    d.sampler = parse_sampler(m, s->get("method") ? r.at(*s->get("method")) : r.at(*s));
    d.samples = r.integer(*s, "samples", "sampling", 0, 1);
    d.max_points = r.integer(*s, "max_points", "sampling", kDefaultMaxPoints, 1);
    if (d.max_points > kLargestMaxPoints)
      throw Error(fmt::format("{}: [sampling] max_points = {} must be <= {}", r.at(*s->get("max_points")), d.max_points,
                              kLargestMaxPoints));
    d.seed = static_cast<std::uint64_t>(r.integer(*s, "seed", "sampling", 0, 0));
    if (const auto* n = s->get("scramble")) {
      if (!n->is_boolean()) throw Error(fmt::format("{}: [sampling] scramble expects true or false", r.at(*n)));
      d.scramble = n->as_boolean()->get();
    }
    const auto pts = r.string(*s, "points", "sampling");
    if (!pts.empty()) {
      d.points_csv = fs::absolute(d.file.parent_path() / pts).lexically_normal();
      if (d.sampler != Sampler::List)
        throw Error(fmt::format("{}: [sampling] points = \"{}\" needs method = \"list\"", r.at(*s->get("points")), pts));
    }
  }
  check_sampler_needs(d, r, root);

  if (const auto* cs = root["constraint"].as_array())
    for (const auto& t : *cs) {
      const auto& ct = *t.as_table();
      r.check_keys(ct, "constraint");
      Constraint c;
      c.origin = r.at(ct);
      c.text = r.string(ct, "expr", "constraint");
      if (c.text.empty()) throw Error(fmt::format("{}: [[constraint]] needs expr = \"...\" (e.g. \"laser.power_W / laser.speed_m_per_s\")", c.origin));
      c.origin = r.at(*ct.get("expr"));
      c.expr = Expr::parse(c.text, c.origin);
      c.name = r.string(ct, "name", "constraint", c.text);
      if (ct.get("name")) check_printable_name(c.name, "[[constraint]] name", r.at(*ct.get("name")));
      const auto bound = [&](const char* key) -> std::optional<double> {
        const auto* n = ct.get(key);
        if (!n) return std::nullopt;
        const double v = r.number(ct, key, "constraint", 0.0);
        if (!std::isfinite(v)) throw Error(fmt::format("{}: [[constraint]] {} = {} expects a finite number", r.at(*n), key, v));
        return v;
      };
      c.min = bound("min");
      c.max = bound("max");
      if (!c.min && !c.max) throw Error(fmt::format("{}: [[constraint]] needs min and/or max", c.origin));
      if (c.min && c.max && !(*c.max >= *c.min))
        throw Error(fmt::format("{}: [[constraint]] min = {} is above max = {}", c.origin, *c.min, *c.max));
      d.constraints.push_back(std::move(c));
    }

  if (const auto* e = root["execution"].as_table()) {
    r.check_keys(*e, "execution");
    d.exec.jobs = static_cast<int>(r.integer(*e, "jobs", "execution", 0, 1));
    d.exec.timeout_s = r.number(*e, "timeout_s", "execution", 0.0);
    if (d.exec.timeout_s < 0.0) throw Error(fmt::format("{}: [execution] timeout_s must be >= 0 (0 = no limit)", r.at(*e->get("timeout_s"))));
    d.exec.retries = static_cast<int>(r.integer(*e, "retries", "execution", 0, 0));
    d.exec.threads_per_case = static_cast<int>(r.integer(*e, "threads_per_case", "execution", 0, 0));
    const auto pol = r.string(*e, "on_failure", "execution", d.exec.retries > 0 ? "retry" : "continue");
    if (pol == "abort") d.exec.policy = FailurePolicy::Abort;
    else if (pol == "retry") d.exec.policy = FailurePolicy::Retry;
    else if (pol == "continue") d.exec.policy = FailurePolicy::Continue;
    else
      throw Error(fmt::format("{}: [execution] on_failure = \"{}\": expected abort, retry or continue{}", r.at(*e->get("on_failure")),
                              pol, did_you_mean(pol, {"abort", "retry", "continue"})));
    normalize_execution(d.exec);
    if (const auto* n = e->get("solver")) {
      const auto* arr = n->as_array();
      if (!arr || arr->empty()) throw Error(fmt::format("{}: [execution] solver expects [\"program\", \"arg\", ...]", r.at(*n)));
      for (const auto& a : *arr) {
        if (!a.is_string()) throw Error(fmt::format("{}: [execution] solver expects strings", r.at(*n)));
        d.exec.solver.push_back(a.as_string()->get());
      }
      // A relative program path is relative to the design file (a bare name is looked up in PATH).
      if (d.exec.solver[0].find('/') != std::string::npos && fs::path(d.exec.solver[0]).is_relative())
        d.exec.solver[0] = (d.file.parent_path() / d.exec.solver[0]).lexically_normal().string();
    }
  }
  return d;
}

namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  for (auto& s : out) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? "" : s.substr(b, e - b + 1);
  }
  return out;
}

}  // namespace

std::vector<Point> read_points_csv(const fs::path& file) {
  std::istringstream in{std::string(io::strip_utf8_bom(io::read_text_file(file, "points file")))};
  std::string line;
  std::vector<std::string> header;
  std::vector<const io::SceneKey*> keys;
  std::vector<Point> points;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    auto cells = split_csv_line(line);
    if (header.empty()) {
      header = cells;
      for (std::size_t c = 0; c < header.size(); ++c) {
        const auto* k = io::find_scene_key(header[c]);
        if (!k) {
          const auto hint = io::closest_scene_key(header[c]);
          throw Error(fmt::format("{}:{}: column {} '{}' is not a scene key{}", file.string(), lineno, c + 1, header[c],
                                  did_you_mean(hint)));
        }
        if (k->type != io::KeyType::Number && k->type != io::KeyType::Integer && k->type != io::KeyType::String &&
            k->type != io::KeyType::Boolean)
          throw Error(fmt::format("{}:{}: column '{}' is a list-valued key; points files hold scalar keys only", file.string(),
                                  lineno, header[c]));
        keys.push_back(k);
      }
      continue;
    }
    if (cells.size() != header.size())
      throw Error(fmt::format("{}:{}: {} values, expected {} (one per header column)", file.string(), lineno, cells.size(), header.size()));
    Point p = json::object();
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const auto& s = cells[c];
      const auto where = fmt::format("{}:{}:{}", file.string(), lineno, c + 1);
      json v;
      char* end = nullptr;
      switch (keys[c]->type) {
        case io::KeyType::Number:
          v = std::strtod(s.c_str(), &end);
          if (s.empty() || *end) throw Error(fmt::format("{}: {} expects a number, got '{}'", where, header[c], s));
          break;
        case io::KeyType::Integer:
          v = std::strtoll(s.c_str(), &end, 10);
          if (s.empty() || *end) throw Error(fmt::format("{}: {} expects an integer, got '{}'", where, header[c], s));
          break;
        case io::KeyType::Boolean:
          if (s != "true" && s != "false") throw Error(fmt::format("{}: {} expects true or false, got '{}'", where, header[c], s));
          v = s == "true";
          break;
        default:
          v = s;
      }
      p[header[c]] = v;
    }
    points.push_back(std::move(p));
  }
  if (points.empty()) throw Error(fmt::format("{}: no points (a header row of dotted keys, then one row per point)", file.string()));
  return points;
}

}  // namespace lpbf::campaign
