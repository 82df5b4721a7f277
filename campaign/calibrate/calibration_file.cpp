#include "campaign/calibrate/calibration_file.hpp"

#include <cmath>

#include <fmt/core.h>
#include <toml++/toml.h>

#include "campaign/calibrate/units.hpp"
#include "solver/base/error.hpp"
#include "solver/base/spelling.hpp"
#include "solver/io/scene_schema.hpp"
#include "solver/io/text_file.hpp"
#include "solver/base/toml_reader.hpp"

namespace lpbf::calibrate {

namespace {

// Top-level blocks of summary.json (docs/design.md "Data contracts") a target may point into.
const std::vector<std::string> kSummaryBlocks = {"melt_pool", "cooling_rate_K_per_s", "phases", "energy", "counts",
                                                 "timing"};

struct Reader {
  std::string file;

  std::string at(const toml::node& n) const { return toml_where(file, n.source()); }
  int line(const toml::node& n) const { return static_cast<int>(n.source().begin.line); }

  // Every key of `table` must be in `known`.
  void only(const toml::table& table, const std::string& prefix, const std::vector<std::string>& known) const {
    check_known_keys(table, known, file, prefix);
  }

  std::string string(const toml::table& t, const char* key, const std::string& where, bool required,
                     const std::string& fallback = "") const {
    const toml::node* n = t.get(key);
    if (!n) {
      if (required) throw Error(fmt::format("{}: missing required key '{}'", where, key));
      return fallback;
    }
    if (!n->is_string()) throw Error(fmt::format("{}: '{}' must be a string", at(*n), key));
    return n->as_string()->get();
  }

  double number(const toml::table& t, const char* key, const std::string& where, std::optional<double> fallback) const {
    const toml::node* n = t.get(key);
    if (!n) {
      if (!fallback) throw Error(fmt::format("{}: missing required key '{}'", where, key));
      return *fallback;
    }
    const auto v = number_of(*n);
    if (!v) throw Error(fmt::format("{}: '{}' must be a number", at(*n), key));
    if (!std::isfinite(*v)) throw Error(fmt::format("{}: '{}' must be finite", at(*n), key));
    return *v;
  }

  // An integer or float node as a double; nullopt for anything else.
  static std::optional<double> number_of(const toml::node& n) {
    if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
    if (const auto* f = n.as_floating_point()) return f->get();
    return std::nullopt;
  }

  int integer(const toml::table& t, const char* key, int fallback, int min) const {
    const toml::node* n = t.get(key);
    if (!n) return fallback;
    if (!n->is_integer()) throw Error(fmt::format("{}: '{}' must be an integer", at(*n), key));
    const auto v = n->as_integer()->get();
    if (v < min || v > 1000000) throw Error(fmt::format("{}: '{}' = {} must be between {} and 1000000", at(*n), key, v, min));
    return static_cast<int>(v);
  }

  // [[calibration.<name>]] entries.
  std::vector<const toml::table*> entries(const toml::table& cal, const char* name, bool required,
                                          const std::string& where) const {
    std::vector<const toml::table*> out;
    const toml::node* n = cal.get(name);
    if (!n) {
      if (required) throw Error(fmt::format("{}: needs at least one [[calibration.{}]]", where, name));
      return out;
    }
    const auto* arr = n->as_array();
    if (!arr) throw Error(fmt::format("{}: 'calibration.{}' must be an array of tables [[calibration.{}]]", at(*n), name, name));
    for (const auto& e : *arr) {
      if (!e.is_table()) throw Error(fmt::format("{}: each calibration.{} entry must be a table", at(e), name));
      out.push_back(e.as_table());
    }
    if (required && out.empty()) throw Error(fmt::format("{}: needs at least one [[calibration.{}]]", where, name));
    return out;
  }
};

const io::SceneKey& numeric_scene_key(const std::string& key, const std::string& where, const char* role) {
  const io::SceneKey* k = io::find_scene_key(key);
  if (!k) {
    const auto hint = io::closest_scene_key(key);
    throw Error(fmt::format("{}: {} key '{}' is not a scene key{}", where, role, key,
                            did_you_mean(hint)));
  }
  if (k->type != io::KeyType::Number)
    throw Error(fmt::format("{}: {} key '{}' is not a number in the scene ({})", where, role, key, k->doc));
  return *k;
}

Algorithm algorithm_from(const std::string& s, const std::string& where) {
  for (const Algorithm a : {Algorithm::Bobyqa, Algorithm::Cobyla, Algorithm::Sbplx, Algorithm::Direct, Algorithm::Crs2})
    if (algorithm_name(a) == s) return a;
  throw Error(fmt::format("{}: algorithm = \"{}\" is not known: expected bobyqa, cobyla, sbplx, direct or crs2", where, s));
}

ParameterSpec read_parameter(const Reader& r, const toml::table& t, std::size_t index) {
  const std::string where = r.at(t);
  r.only(t, "calibration.parameter.", {"key", "start", "bounds"});
  ParameterSpec p;
  p.line = r.line(t);
  p.key = r.string(t, "key", where, true);
  const io::SceneKey& k = numeric_scene_key(p.key, where, "calibration.parameter");
  p.start = r.number(t, "start", where, std::nullopt);
  const toml::node* b = t.get("bounds");
  if (!b) throw Error(fmt::format("{}: calibration.parameter '{}' needs bounds = [lower, upper]", where, p.key));
  const auto* arr = b->as_array();
  if (!arr || arr->size() != 2 || !(*arr)[0].is_number() || !(*arr)[1].is_number())
    throw Error(fmt::format("{}: bounds must be [lower, upper] (two numbers)", r.at(*b)));
  p.lower = (*arr)[0].value<double>().value();
  p.upper = (*arr)[1].value<double>().value();
  const std::string bwhere = r.at(*b);
  if (!(p.lower < p.upper))
    throw Error(fmt::format("{}: calibration.parameter[{}] '{}': bounds [{:g}, {:g}] need lower < upper", bwhere, index,
                            p.key, p.lower, p.upper));
  if (!(p.start >= p.lower && p.start <= p.upper))
    throw Error(fmt::format("{}: calibration.parameter[{}] '{}': bounds [{:g}, {:g}] do not contain start = {:g}", bwhere,
                            index, p.key, p.lower, p.upper, p.start));
  if ((k.min && (k.min_exclusive ? p.lower <= *k.min : p.lower < *k.min)) || (k.max && p.upper > *k.max))
    throw Error(fmt::format("{}: calibration.parameter '{}': bounds [{:g}, {:g}] leave the key's allowed range [{}, {}] ({})",
                            bwhere, p.key, p.lower, p.upper, k.min ? fmt::format("{:g}", *k.min) : "-inf",
                            k.max ? fmt::format("{:g}", *k.max) : "inf", k.doc));
  return p;
}

// What the file is read for: a calibration, or the measured side alone (a study against data).
enum class Use { Calibration, MeasurementMap };

// [calibration] keys that only a fit uses.
const std::vector<std::string> kFitKeys = {"scene",  "mode",       "algorithm", "max_evaluations", "xtol",
                                           "fd_step", "initial_samples", "max_rounds", "seed",  "parameter"};

// A measurement map with a fit's key is refused rather than ignored: a calibration file passed
// as-is would otherwise run its scene's values, not its fitted ones, without saying so.
void refuse_fit_keys(const Reader& r, const toml::table& cal) {
  for (const auto& key : kFitKeys)
    if (const toml::node* n = cal.get(key))
      throw Error(fmt::format("{}: 'calibration.{}' belongs to a calibration (`lpbf calibrate`); a measured-data file for "
                              "`study accuracy --against` maps measured columns only: the scene is the study's SCENE "
                              "argument, and calibrated values go in [calibration] set = [\"key=value\", ...]",
                              r.at(*n), key));
}

CalibrationSpec parse(std::string_view text, const std::filesystem::path& file, Use use) {
  const Reader r{file.string()};
  const bool fit = use == Use::Calibration;
  const toml::table root = parse_toml(text, r.file);
  r.only(root, "", {"calibration"});
  const auto* cal = root.get("calibration") ? root.get("calibration")->as_table() : nullptr;
  if (!cal) throw Error(fmt::format("{}: needs a [calibration] table", r.file));
  const std::string where = r.at(*cal);
  std::vector<std::string> known = {"name", "data", "set", "on_missing", "input", "target", "filter"};
  if (fit) known.insert(known.end(), kFitKeys.begin(), kFitKeys.end());
  else refuse_fit_keys(r, *cal);
  r.only(*cal, "calibration.", known);

  CalibrationSpec s;
  s.file = file;
  const std::filesystem::path dir = file.parent_path();
  s.name = r.string(*cal, "name", where, fit, file.stem().string());
  if (fit) s.scene = dir / r.string(*cal, "scene", where, true);
  s.data = dir / r.string(*cal, "data", where, true);
  const std::string mode = r.string(*cal, "mode", where, false, "direct");
  if (mode == "direct")
    s.mode = Mode::Direct;
  else if (mode == "surrogate")
    s.mode = Mode::Surrogate;
  else
    throw Error(fmt::format("{}: mode = \"{}\": expected \"direct\" or \"surrogate\"", r.at(*cal->get("mode")), mode));
  if (const auto* m = cal->get("on_missing")) {
    const std::string v = r.string(*cal, "on_missing", where, true);
    if (v == "error")
      s.on_missing = OnMissing::Error;
    else if (v != "skip")
      throw Error(fmt::format("{}: on_missing = \"{}\": expected \"skip\" or \"error\" (what an empty target cell means)",
                              r.at(*m), v));
  }
  if (const auto* a = cal->get("algorithm")) s.algorithm = algorithm_from(r.string(*cal, "algorithm", where, true), r.at(*a));
  if (const auto* set = cal->get("set")) {
    const auto* arr = set->as_array();
    if (!arr) throw Error(fmt::format("{}: set must be an array of \"key=value\" strings", r.at(*set)));
    for (const auto& e : *arr) {
      if (!e.is_string() || e.as_string()->get().find('=') == std::string::npos)
        throw Error(fmt::format("{}: set entries must be \"key=value\" strings", r.at(e)));
      s.set.push_back(e.as_string()->get());
    }
  }
  s.max_evaluations = r.integer(*cal, "max_evaluations", s.max_evaluations, 2);
  s.initial_samples = r.integer(*cal, "initial_samples", s.initial_samples, 0);
  s.max_rounds = r.integer(*cal, "max_rounds", s.max_rounds, 1);
  s.seed = r.integer(*cal, "seed", s.seed, 0);
  s.xtol = r.number(*cal, "xtol", where, s.xtol);
  s.fd_step = r.number(*cal, "fd_step", where, s.fd_step);
  if (!(s.xtol > 0 && s.xtol < 1)) throw Error(fmt::format("{}: xtol = {:g} must be in (0, 1) (unit box)", where, s.xtol));
  if (!(s.fd_step > 0 && s.fd_step <= 0.25))
    throw Error(fmt::format("{}: fd_step = {:g} must be in (0, 0.25] (unit box)", where, s.fd_step));

  const auto params = r.entries(*cal, "parameter", fit, where);
  for (std::size_t i = 0; i < params.size(); ++i) {
    s.parameters.push_back(read_parameter(r, *params[i], i));
    for (std::size_t j = 0; j < i; ++j)
      if (s.parameters[j].key == s.parameters[i].key)
        throw Error(fmt::format("{}: parameter '{}' is listed twice", r.at(*params[i]), s.parameters[i].key));
  }
  for (const auto* t : r.entries(*cal, "input", false, where)) {
    const std::string w = r.at(*t);
    r.only(*t, "calibration.input.", {"column", "key", "scale"});
    InputSpec in{r.string(*t, "column", w, true), r.string(*t, "key", w, true), r.number(*t, "scale", w, 1.0), r.line(*t)};
    numeric_scene_key(in.key, w, "calibration.input");
    for (const auto& p : s.parameters)
      if (p.key == in.key) throw Error(fmt::format("{}: '{}' is both a fitted parameter and a data input", w, in.key));
    check_scale(in.column, in.key, in.scale, w);
    s.inputs.push_back(in);
  }
  for (const auto* t : r.entries(*cal, "target", true, where)) {
    const std::string w = r.at(*t);
    r.only(*t, "calibration.target.", {"column", "quantity", "scale", "sd_column", "sd"});
    TargetSpec tg;
    tg.line = r.line(*t);
    tg.column = r.string(*t, "column", w, true);
    tg.quantity = r.string(*t, "quantity", w, true);
    tg.scale = r.number(*t, "scale", w, 1.0);
    tg.sd_column = r.string(*t, "sd_column", w, false);
    if (t->get("sd")) tg.sd = r.number(*t, "sd", w, std::nullopt);
    const std::string block = tg.quantity.substr(0, tg.quantity.find('.'));
    bool known = tg.quantity.find('.') != std::string::npos;
    bool block_known = false;
    for (const auto& b : kSummaryBlocks) block_known = block_known || b == block;
    if (!known || !block_known) {
      const auto hint = closest_word(block, kSummaryBlocks);
      throw Error(fmt::format("{}: quantity '{}' is not a summary.json quantity: expected <block>.<name> with block one of "
                              "melt_pool, cooling_rate_K_per_s, phases, energy, counts, timing{}",
                              w, tg.quantity, did_you_mean(hint)));
    }
    // A fit weighs every observation by its sd; a measurement map may give one, or none.
    if ((!tg.sd_column.empty() && tg.sd) || (fit && tg.sd_column.empty() && !tg.sd))
      throw Error(fmt::format("{}: target '{}' needs {} of sd_column (per-row) or sd (one value, in the quantity's unit)", w,
                              tg.column, fit ? "exactly one" : "at most one"));
    if (tg.sd && !(*tg.sd > 0)) throw Error(fmt::format("{}: sd = {:g} must be > 0", w, *tg.sd));
    check_scale(tg.column, tg.quantity, tg.scale, w);
    if (!tg.sd_column.empty()) check_scale(tg.sd_column, tg.quantity, tg.scale, w);
    s.targets.push_back(tg);
  }
  for (const auto* t : r.entries(*cal, "filter", false, where)) {
    const std::string w = r.at(*t);
    r.only(*t, "calibration.filter.", {"column", "equals", "range"});
    RowFilter f;
    f.line = r.line(*t);
    f.column = r.string(*t, "column", w, true);
    const bool equals = t->get("equals") != nullptr, range = t->get("range") != nullptr;
    if (equals == range)
      throw Error(fmt::format("{}: filter on '{}' needs exactly one of equals = value or range = [lo, hi]", w, f.column));
    if (equals) {
      f.lo = f.hi = r.number(*t, "equals", w, std::nullopt);
    } else {
      const auto* arr = t->get("range")->as_array();
      std::optional<double> lo, hi;
      if (arr && arr->size() == 2) lo = Reader::number_of((*arr)[0]), hi = Reader::number_of((*arr)[1]);
      if (!lo || !hi || !std::isfinite(*lo) || !std::isfinite(*hi) || *lo > *hi)
        throw Error(fmt::format("{}: range must be [lo, hi], two finite numbers with lo <= hi", r.at(*t->get("range"))));
      f.lo = *lo;
      f.hi = *hi;
    }
    s.filters.push_back(f);
  }
  return s;
}

}  // namespace

std::string mode_name(Mode m) { return m == Mode::Direct ? "direct" : "surrogate"; }

CalibrationSpec parse_calibration(std::string_view text, const std::filesystem::path& file) {
  return parse(text, file, Use::Calibration);
}

CalibrationSpec parse_measurement_map(std::string_view text, const std::filesystem::path& file) {
  return parse(text, file, Use::MeasurementMap);
}

CalibrationSpec load_calibration(const std::filesystem::path& file) {
  return parse_calibration(io::read_text_file(file, "calibration file"), file);
}

CalibrationSpec load_measurement_map(const std::filesystem::path& file) {
  return parse_measurement_map(io::read_text_file(file, "measured-data map"), file);
}

}  // namespace lpbf::calibrate
