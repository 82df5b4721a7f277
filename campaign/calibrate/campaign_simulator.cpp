#include "campaign/calibrate/campaign_simulator.hpp"

#include <cmath>
#include <limits>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/manager.hpp"
#include "campaign/plan.hpp"
#include "solver/base/sha256.hpp"
#include "campaign/sidecar_dir.hpp"
#include "campaign/store/database.hpp"
#include "campaign/store/results_reader.hpp"
#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "solver/io/scene_schema.hpp"

namespace lpbf::calibrate {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string path_safe(std::string s) {
  for (auto& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '-';
  return s;
}

struct DbState {
  bool registered = false;
  std::int64_t campaign_id = 0;
  std::set<std::string> in_campaign;
  std::map<std::string, json> results;  // case id -> summary (null unless its result is ok)
  std::string design_toml;              // of its first batch
};

DbState read_state(const std::string& db_path, const std::string& campaign, const std::vector<std::string>& ids) {
  DbState st;
  if (campaign::is_new_database(db_path)) return st;
  campaign::ResultsReader rd(db_path);
  if (const auto id = rd.campaign_id(campaign)) {
    st.registered = true;
    st.campaign_id = *id;
    st.in_campaign = rd.case_ids(campaign);
    st.design_toml = rd.design_toml(campaign, 0).value_or("");
  }
  for (const auto& id : ids) {
    if (st.results.count(id)) continue;
    if (const auto r = rd.result(id)) st.results[id] = r->status == campaign::AttemptStatus::Ok ? r->summary : json();
  }
  return st;
}

json::json_pointer pointer_of(const std::string& dotted) {
  std::string p = "/" + dotted;
  for (auto& c : p)
    if (c == '.') c = '/';
  return json::json_pointer(p);
}

}  // namespace

CampaignSimulator::CampaignSimulator(const CalibrationSpec& spec, const CalibrationProblem& problem, EngineOptions options)
    : spec_(spec), problem_(problem), opt_(std::move(options)) {
  if (opt_.db.empty()) throw Error("calibrate: --db FILE.db is required (every solver case is stored there)");
  const json base = io::load_scene(spec_.scene, spec_.set);
  solver_ = campaign::resolve_solver(campaign::Design{});
  const std::string hash = sha256_hex(io::canonical_dump(base) + "\n" + solver_.identity).substr(0, 8);
  name_ = fmt::format("calibration:{}:{}", spec_.name, hash);
  const fs::path db = fs::absolute(opt_.db), own = path_safe(spec_.name + "-" + hash);
  fs::path dir = campaign::sidecar_dir(db, ".calib") / own;
  // Designs stored with a relative points file (batch-0000.csv) read it from where it was written.
  if (const fs::path earlier = campaign::legacy_sidecar_dir(db, ".calib") / own; !fs::exists(dir) && fs::exists(earlier)) dir = earlier;
  design_file_ = dir / "design.toml";
}

campaign::Design CampaignSimulator::design_for(const std::vector<campaign::Point>& points) const {
  // A list design whose factors are the data rows' settings and the parameters, one level per point.
  std::vector<campaign::ListFactor> factors;
  for (const auto& [key, v] : points.front().items()) factors.push_back({key, {}});
  for (const auto& p : points)
    for (auto& f : factors) f.levels.push_back(p.at(f.key));
  campaign::DesignHead head;
  head.file = design_file_;
  head.name = name_;
  head.description = fmt::format("solver cases of calibration {} ({})", spec_.name, spec_.file.filename().string());
  head.scene_file = spec_.scene;
  head.sets = spec_.set;
  campaign::Execution exec;
  exec.timeout_s = opt_.timeout_s;
  exec.retries = opt_.retries;
  exec.policy = campaign::FailurePolicy::Continue;
  return campaign::list_design(head, factors, exec);
}

std::vector<campaign::Point> CampaignSimulator::points_for(const Eigen::MatrixXd& params) const {
  // Typed as a points file types its columns, so the points (and hence the case ids) are what
  // `campaign run --points` registers.
  auto typed = [](const std::string& key, double v) {
    const auto* k = io::find_scene_key(key);
    return k && k->type == io::KeyType::Integer ? json(static_cast<std::int64_t>(v)) : json(v);
  };
  std::vector<campaign::Point> points;
  for (Eigen::Index j = 0; j < params.rows(); ++j)
    for (const auto& row : problem_.rows) {
      campaign::Point p = json::object();
      for (const auto& [key, v] : row.settings) p[key] = typed(key, v);
      for (Eigen::Index k = 0; k < params.cols(); ++k) p[spec_.parameters[static_cast<std::size_t>(k)].key] = typed(spec_.parameters[static_cast<std::size_t>(k)].key, params(j, k));
      points.push_back(std::move(p));
    }
  return points;
}

Eigen::MatrixXd CampaignSimulator::operator()(const Eigen::MatrixXd& params) {
  const auto points = points_for(params);
  DbState st = read_state(opt_.db, name_, {});
  // A registered campaign keeps its first design (a rerun of it resumes); new points extend it.
  const campaign::Design design = st.registered ? campaign::parse_design(st.design_toml, design_file_) : design_for(points);
  const auto planned = campaign::plan_cases(design, points, solver_.identity, spec_.file.filename().string());
  std::vector<std::string> ids;
  for (const auto& p : planned) ids.push_back(p.case_id);
  st = read_state(opt_.db, name_, ids);

  std::vector<std::string> missing;
  std::set<std::string> seen;
  for (const auto& id : ids)
    if (!st.results.count(id) && seen.insert(id).second) missing.push_back(id);
  if (!missing.empty()) {
    campaign::RunOptions o;
    o.solver = solver_;
    o.db_label = opt_.db;
    o.jobs = opt_.jobs;
    o.quiet = opt_.quiet || missing.size() <= 16;
    std::vector<campaign::PointBatch> batches;
    if (st.registered) {
      // New points go in as a batch of the campaign; points registered earlier but not finished
      // (an interrupted run) are picked up by the engine's queue either way.
      campaign::PointBatch b;
      std::set<std::string> added;
      for (std::size_t i = 0; i < points.size(); ++i)
        if (!st.in_campaign.count(ids[i]) && added.insert(ids[i]).second) b.points.push_back(points[i]);
      if (!b.points.empty()) {
        b.digest = sha256_hex(json(b.points).dump());
        b.origin = fmt::format("points-{}", b.digest.substr(0, 12));
        o.extend = true;
        batches.push_back(std::move(b));
      }
    }
    const int code = campaign::run_campaign(design, batches, o, opt_.db, nullptr);
    if (code == 130)
      throw Error(fmt::format("calibrate: interrupted; finished cases are stored in {}, rerun the same command to resume", opt_.db));
    solved_ += static_cast<int>(missing.size());
    st = read_state(opt_.db, name_, ids);
  }
  campaign_id_ = st.campaign_id;

  const std::size_t rows = problem_.rows.size();
  Eigen::MatrixXd sim(params.rows(), static_cast<Eigen::Index>(problem_.observations.size()));
  for (Eigen::Index j = 0; j < params.rows(); ++j) {
    std::vector<std::string> row_ids(ids.begin() + static_cast<std::ptrdiff_t>(j * rows),
                                     ids.begin() + static_cast<std::ptrdiff_t>((j + 1) * rows));
    for (const auto& id : row_ids) used_.insert(id);
    const Eigen::VectorXd v = params.row(j).transpose();
    ids_[std::vector<double>(v.data(), v.data() + v.size())] = row_ids;
    for (std::size_t k = 0; k < problem_.observations.size(); ++k) {
      const auto& o = problem_.observations[k];
      const auto it = st.results.find(row_ids[o.row]);
      double value = std::numeric_limits<double>::quiet_NaN();
      if (it != st.results.end() && it->second.is_object()) {
        const auto ptr = pointer_of(spec_.targets[o.target].quantity);
        if (it->second.contains(ptr) && it->second.at(ptr).is_number()) value = it->second.at(ptr).get<double>();
      }
      sim(j, static_cast<Eigen::Index>(k)) = std::isfinite(value) ? value : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return sim;
}

std::vector<std::string> CampaignSimulator::case_ids(const Eigen::VectorXd& params) const {
  const auto it = ids_.find(std::vector<double>(params.data(), params.data() + params.size()));
  return it == ids_.end() ? std::vector<std::string>{} : it->second;
}

}  // namespace lpbf::calibrate
