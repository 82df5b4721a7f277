#include "campaign/surrogate/model_store.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "campaign/store/database.hpp"
#include "campaign/store/user_query.hpp"
#include "campaign/store/summary_columns.hpp"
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

TrainingSet load_training_set(campaign::ResultsReader& rd, const std::string& campaign, const std::vector<std::string>& inputs,
                              const std::string& response) {
  if (inputs.empty()) throw Error("surrogate: give at least one input (--inputs laser.power_W,laser.speed_m_per_s)");
  TrainingSet t;
  t.response = canonical_response(response);
  if (const auto id = rd.campaign_id(campaign)) {
    t.campaign_id = *id;
  } else {
    std::vector<std::string> names;
    for (const auto& c : rd.campaigns()) names.push_back(c.name);
    std::sort(names.begin(), names.end());
    throw Error(fmt::format("{}: no campaign '{}' (campaigns: {})", rd.path(), campaign,
                            names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "))));
  }
  const auto ptr = pointer_of(t.response);
  std::vector<std::vector<double>> rows;
  std::vector<double> ys;
  for (const auto& c : rd.ok_cases(t.campaign_id)) {
    const json& scene = c.key.at("scene");
    const json& summary = c.summary;
    const std::string where = fmt::format("{}: campaign '{}', case {}", rd.path(), campaign, c.case_id.substr(0, 12));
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
    t.case_ids.push_back(c.case_id);
    const auto reg = json::json_pointer("/melt_pool/regime");
    t.regimes.push_back(summary.contains(reg) && summary.at(reg).is_string() ? summary.at(reg).get<std::string>() : "");
  }
  if (rows.empty())
    throw Error(fmt::format("{}: campaign '{}' has no finished case with a finite {} ({} without one)", rd.path(), campaign,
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

std::int64_t save_model(campaign::CampaignStore& store, const Surrogate& m, std::int64_t campaign_id, const std::string& created_utc) {
  campaign::SurrogateRecord r;
  r.campaign_id = campaign_id;
  r.kind = model_kind_name(m.kind());
  r.inputs_json = json(m.inputs()).dump();
  r.response = m.response();
  r.training_sha256 = m.training_hash();
  r.training_points = static_cast<std::int64_t>(m.training_y().size());
  r.hyper_json = m.hyper_json().dump();
  r.cross_validation = m.cross_validation();
  r.model_json = m.to_json().dump();
  r.created_utc = created_utc;
  return store.save_surrogate(r);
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
  campaign::ResultsReader rd(db_path);
  if (!rd.has_surrogates_table())
    throw Error(fmt::format("{}: no surrogate has been fitted into this database (run `lpbf surrogate fit` first)", db_path));
  const auto model = rd.surrogate_model_json(static_cast<std::int64_t>(std::stoll(ref)));
  if (!model)
    throw Error(fmt::format("{}: no surrogate with id {} ({} model(s) stored; list them with `lpbf query --db {} \"{}\"`)",
                            db_path, ref, rd.surrogate_count(), db_path, campaign::kListModelsQuery));
  return Surrogate::from_json(json::parse(*model));
}

}  // namespace lpbf::surrogate
