#include "campaign/surrogate/model_store.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "campaign/store.hpp"
#include "campaign/summary_columns.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"

namespace lpbf::surrogate {

using nlohmann::json;

namespace {

json::json_pointer pointer_of(const std::string& dotted) {
  std::string p = "/" + dotted;
  for (auto& c : p)
    if (c == '.') c = '/';
  return json::json_pointer(p);
}

// A dotted scene key, or the scene key whose `results`-view column is `name`.
std::string scene_key_for(const json& scene, const std::string& name, const std::string& where) {
  if (name.find('.') != std::string::npos) {
    if (!io::has_scene_value(scene, name))
      throw Error(fmt::format("{}: input '{}' is not a scene key (see `lpbf scene --keys`)", where, name));
    return name;
  }
  std::vector<std::string> matches;
  for (const auto& [table, keys] : scene.items())
    if (keys.is_object())
      for (const auto& [key, value] : keys.items())
        if (campaign::view_column_for(table + "." + key) == name) matches.push_back(table + "." + key);
  if (matches.size() != 1)
    throw Error(fmt::format("{}: input '{}' is {} (give a dotted scene key such as laser.power_W)", where, name,
                            matches.empty() ? "neither a scene key nor a results column"
                                            : fmt::format("ambiguous: {}", fmt::join(matches, ", "))));
  return matches.front();
}

}  // namespace

std::string canonical_response(const std::string& name) {
  if (name.find('.') != std::string::npos) return name;
  for (const auto& c : campaign::summary_columns())
    if (name == c.column) {
      if (c.type != 'R' && c.type != 'I')
        throw Error(fmt::format("response '{}' is a text column; a surrogate needs a numeric quantity", name));
      std::string d = std::string(c.pointers.front()).substr(1);
      for (auto& ch : d)
        if (ch == '/') ch = '.';
      return d;
    }
  throw Error(fmt::format("response '{}' is neither a dotted summary quantity (melt_pool.depth_m) nor a results column "
                          "(melt_depth_m, melt_width_m, cooling_median_K_per_s, alpha_ms, ...)",
                          name));
}

TrainingSet load_training_set(campaign::Db& db, const std::string& campaign, const std::vector<std::string>& inputs,
                              const std::string& response) {
  if (inputs.empty()) throw Error("surrogate: give at least one input (--inputs laser.power_W,laser.speed_m_per_s)");
  TrainingSet t;
  t.response = canonical_response(response);
  {
    campaign::Stmt s(db, "SELECT campaign_id FROM campaign WHERE name = ?");
    s.bind(1, campaign);
    if (!s.step()) {
      std::vector<std::string> names;
      campaign::Stmt all(db, "SELECT name FROM campaign ORDER BY name");
      while (all.step()) names.push_back(all.text(0));
      throw Error(fmt::format("{}: no campaign '{}' (campaigns: {})", db.path(), campaign,
                              names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "))));
    }
    t.campaign_id = s.i64(0);
  }
  campaign::Stmt s(db,
                   "SELECT c.case_id, c.key_json, r.summary_json FROM point p JOIN case_ c ON c.case_id = p.case_id "
                   "JOIN result r ON r.case_id = c.case_id WHERE p.campaign_id = ? AND r.status = 'ok' "
                   "GROUP BY c.case_id ORDER BY min(p.point_index)");
  s.bind(1, t.campaign_id);
  const auto ptr = pointer_of(t.response);
  std::vector<std::vector<double>> rows;
  std::vector<double> ys;
  while (s.step()) {
    const json scene = json::parse(s.text(1)).at("scene");
    const json summary = json::parse(s.text(2));
    const std::string where = fmt::format("{}: campaign '{}', case {}", db.path(), campaign, s.text(0).substr(0, 12));
    if (t.inputs.empty())
      for (const auto& in : inputs) t.inputs.push_back(scene_key_for(scene, in, where));
    std::vector<double> x;
    for (const auto& key : t.inputs) {
      const json& v = io::scene_value(scene, key);
      if (!v.is_number()) throw Error(fmt::format("{}: input {} = {} is not a number", where, key, v.dump()));
      x.push_back(v.get<double>());
    }
    if (!summary.contains(ptr) || !summary.at(ptr).is_number() || !std::isfinite(summary.at(ptr).get<double>())) {
      if (!summary.contains(ptr) && rows.empty() && t.skipped == 0 && !summary.contains(ptr.parent_pointer()))
        throw Error(fmt::format("{}: summary.json has no '{}' (response names a summary quantity, e.g. melt_pool.depth_m)",
                                where, t.response));
      ++t.skipped;
      continue;
    }
    rows.push_back(std::move(x));
    ys.push_back(summary.at(ptr).get<double>());
    t.case_ids.push_back(s.text(0));
    const auto reg = json::json_pointer("/melt_pool/regime");
    t.regimes.push_back(summary.contains(reg) && summary.at(reg).is_string() ? summary.at(reg).get<std::string>() : "");
  }
  if (rows.empty())
    throw Error(fmt::format("{}: campaign '{}' has no finished case with a finite {} ({} without one)", db.path(), campaign,
                            t.response, t.skipped));
  t.X.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(t.inputs.size()));
  t.y.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t k = 0; k < rows[i].size(); ++k)
      t.X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = rows[i][k];
    t.y[static_cast<Eigen::Index>(i)] = ys[i];
  }
  return t;
}

std::int64_t save_model(campaign::Db& db, const Surrogate& m, std::int64_t campaign_id, const std::string& created_utc) {
  const json& cv = m.cross_validation();
  campaign::Stmt s(db,
                   "INSERT INTO surrogate(campaign_id, kind, inputs_json, response, training_sha256, training_points, hyper_json, "
                   "cv_folds, cv_rmse, cv_relative_rmse, cv_json, model_json, created_utc) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)");
  if (campaign_id > 0) s.bind(1, campaign_id);
  else s.bind_null(1);
  s.bind(2, model_kind_name(m.kind())).bind(3, json(m.inputs()).dump()).bind(4, m.response()).bind(5, m.training_hash())
      .bind(6, static_cast<std::int64_t>(m.training_y().size())).bind(7, m.hyper_json().dump());
  if (cv.is_object()) s.bind(8, cv.at("folds").get<int>()).bind(9, cv.at("rmse").get<double>()).bind(10, cv.at("relative_rmse").get<double>()).bind(11, cv.dump());
  else s.bind_null(8).bind_null(9).bind_null(10).bind_null(11);
  s.bind(12, m.to_json().dump()).bind(13, created_utc).run();
  return db.last_insert_id();
}

Surrogate load_model(const std::string& db_path, const std::string& ref) {
  const bool is_id = !ref.empty() && ref.find_first_not_of("0123456789") == std::string::npos;
  if (!is_id) {
    std::ifstream in(ref);
    if (!in) throw Error(fmt::format("--model {}: neither a model id of {} nor a readable model file", ref, db_path));
    std::stringstream ss;
    ss << in.rdbuf();
    try {
      return Surrogate::from_json(json::parse(ss.str()));
    } catch (const json::exception& e) {
      throw Error(fmt::format("{}: not a surrogate model file: {}", ref, e.what()));
    }
  }
  if (db_path.empty()) throw Error(fmt::format("--model {}: a model id needs --db FILE.db", ref));
  auto db = campaign::open_reader(db_path);
  if (db->scalar_int("SELECT count(*) FROM sqlite_master WHERE name = 'surrogate'") == 0)
    throw Error(fmt::format("{}: no surrogate has been fitted into this database (run `lpbf surrogate fit` first)", db_path));
  campaign::Stmt s(*db, "SELECT model_json FROM surrogate WHERE model_id = ?");
  s.bind(1, static_cast<std::int64_t>(std::stoll(ref)));
  if (!s.step()) {
    const auto n = db->scalar_int("SELECT count(*) FROM surrogate");
    throw Error(fmt::format("{}: no surrogate with id {} ({} model(s) stored; list them with "
                            "`lpbf query --db {} \"SELECT model_id, kind, response, cv_rmse FROM surrogate\"`)",
                            db_path, ref, n, db_path));
  }
  return Surrogate::from_json(json::parse(s.text(0)));
}

}  // namespace lpbf::surrogate
