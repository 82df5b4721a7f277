#include "campaign/calibrate/observations.hpp"

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/io/scene_schema.hpp"

namespace lpbf::calibrate {

Eigen::VectorXd CalibrationProblem::measured() const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(observations.size()));
  for (std::size_t i = 0; i < observations.size(); ++i) v[static_cast<Eigen::Index>(i)] = observations[i].measured;
  return v;
}

Eigen::VectorXd CalibrationProblem::sd() const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(observations.size()));
  for (std::size_t i = 0; i < observations.size(); ++i) v[static_cast<Eigen::Index>(i)] = observations[i].sd;
  return v;
}

CalibrationProblem build_problem(const CalibrationSpec& spec, const MeasuredTable& table, RowSet rows) {
  const std::string file = spec.file.string();
  auto origin = [&](int line) { return fmt::format("{}:{}", file, line); };
  std::vector<std::size_t> in_cols, tg_cols, sd_cols;
  for (const auto& in : spec.inputs) in_cols.push_back(table.column(in.column, origin(in.line)));
  for (const auto& t : spec.targets) {
    tg_cols.push_back(table.column(t.column, origin(t.line)));
    sd_cols.push_back(t.sd_column.empty() ? SIZE_MAX : table.column(t.sd_column, origin(t.line)));
  }

  std::vector<std::size_t> filter_cols;
  for (const auto& f : spec.filters) filter_cols.push_back(table.column(f.column, origin(f.line)));

  CalibrationProblem p;
  for (std::size_t r = 0; r < table.rows(); ++r) {
    const auto where = [&](std::size_t col) {
      return fmt::format("{}:{}: column '{}'", table.source(), table.line_of(r), table.columns()[col]);
    };
    bool selected = true;
    for (std::size_t f = 0; f < spec.filters.size(); ++f) {
      const auto v = table.number(r, filter_cols[f]);
      selected = selected && v && spec.filters[f].holds(*v);
    }
    std::vector<Observation> obs;
    std::vector<std::size_t> empty;  // targets with an empty cell
    for (std::size_t t = 0; t < spec.targets.size(); ++t) {
      const auto value = table.number(r, tg_cols[t]);
      if (!value) {
        empty.push_back(t);
        continue;
      }
      const TargetSpec& tg = spec.targets[t];
      double sd = 0;  // neither sd nor sd_column: a measurement map, where no fit weighs the rows
      if (tg.sd) {
        sd = *tg.sd;
      } else if (!tg.sd_column.empty()) {
        const auto s = table.number(r, sd_cols[t]);
        if (!s) throw Error(fmt::format("{}: empty, but '{}' is measured in this row", where(sd_cols[t]), tg.column));
        if (!(*s > 0)) throw Error(fmt::format("{}: standard deviation {:g} must be > 0", where(sd_cols[t]), *s));
        sd = *s * tg.scale;
      }
      obs.push_back({p.rows.size(), t, *value * tg.scale, sd});
    }
    if (selected != (rows == RowSet::Fitted)) {
      if (!obs.empty()) p.filtered_out.push_back(table.line_of(r));
      continue;
    }
    if (!empty.empty()) {
      if (spec.on_missing == OnMissing::Error)
        throw Error(fmt::format("{}: the target cell is empty, and {} sets on_missing = \"error\" (\"skip\" leaves it out "
                                "with a warning)",
                                where(tg_cols[empty[0]]), file));
      EmptyTargets e{table.line_of(r), {}, obs.empty()};
      for (const std::size_t t : empty) e.columns.push_back(spec.targets[t].column);
      p.empty_targets.push_back(std::move(e));
    }
    if (obs.empty()) continue;
    DataRow row;
    row.line = table.line_of(r);
    for (std::size_t i = 0; i < spec.inputs.size(); ++i) {
      const auto value = table.number(r, in_cols[i]);
      if (!value) throw Error(fmt::format("{}: empty input cell in a measured row", where(in_cols[i])));
      const double v = *value * spec.inputs[i].scale;
      const io::SceneKey* k = io::find_scene_key(spec.inputs[i].key);
      if ((k->min && (k->min_exclusive ? v <= *k->min : v < *k->min)) || (k->max && v > *k->max))
        throw Error(fmt::format("{}: {:g} x scale {:g} = {:g} is outside the range of {} ({})", where(in_cols[i]), *value,
                                spec.inputs[i].scale, v, spec.inputs[i].key, k->doc));
      row.settings.emplace_back(spec.inputs[i].key, v);
    }
    p.rows.push_back(std::move(row));
    p.observations.insert(p.observations.end(), obs.begin(), obs.end());
  }
  if (rows == RowSet::LeftOut) return p;
  if (p.observations.empty() && !p.filtered_out.empty())
    throw Error(fmt::format("{}: the [[calibration.filter]] entries leave none of the {} measured rows", file,
                            p.filtered_out.size()));
  if (p.observations.empty()) throw Error(fmt::format("{}: no row has a measured value for any target", table.source()));
  return p;
}

std::string empty_target_warnings(const CalibrationProblem& p, const MeasuredTable& table) {
  std::string out;
  for (const auto& e : p.empty_targets) {
    std::string cols;
    for (const auto& c : e.columns) cols += fmt::format("{}'{}'", cols.empty() ? "" : ", ", c);
    out += fmt::format("warning: {}:{}: empty target cell in column {}: {}\n", table.source(), e.line, cols,
                       e.row_skipped ? "row skipped (no target measured; on_missing = \"error\" refuses such rows)"
                                     : "not measured there, the row is used for its other targets");
  }
  return out;
}

}  // namespace lpbf::calibrate
