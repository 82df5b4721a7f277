#pragma once
// `lpbf study accuracy`: the fidelity ladder run as one campaign. Every (rung, spacing)
// is a design point of a list design over physics.enable x numerics.spacing_m, so the study is
// content-addressed, resumable and stored in the same results database as any campaign; the
// report (accuracy_report.hpp) reads it back.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "campaign/design.hpp"

namespace lpbf::campaign {

struct Rung {
  int number;
  std::vector<std::string> physics;   // physics.enable of the rung
  std::string what;
};

// 0 analytic (Eagar-Tsai); 1 SPH conduction on the frozen geometry; 2 + phase change, radiation,
// plate sink, kinetics; 3 + melt flow, recoil, grain contact.
const std::vector<Rung>& fidelity_ladder();
const Rung& ladder_rung(int number);            // throws lpbf::Error for a rung that does not exist
// "" when every module of the rung is in this build, else which are missing.
std::string rung_unavailable(const Rung& rung);
// The rung whose physics set equals `physics` (order-insensitive), or nullptr.
const Rung* rung_of(const std::vector<std::string>& physics);

struct StudyRequest {
  std::filesystem::path scene_file;
  std::string db;
  std::vector<int> rungs = {0, 1, 2};
  std::vector<double> spacings_m = {10e-6, 7.5e-6, 5e-6};
  std::vector<std::string> sets;          // base-scene overrides "key=value"
  // Measured rows (`--against`, study_against.hpp): every (rung, spacing) runs once per row, the
  // row's scene settings (key, SI value) as further factors of the list design. Empty: once.
  std::vector<std::vector<std::pair<std::string, double>>> row_settings;
  std::string rows_label;                 // named in the derived campaign name, e.g. the data map's stem
  std::string name;                       // campaign name; "" = derived from scene, rungs, spacings, sets
  int jobs = 1;                           // 1: every case gets all cores, so wall times compare
  double timeout_s = 3600.0;
  std::filesystem::path work_dir;         // default: <db file name>.cases
  bool quiet = false;
};

// Checks rungs (known, available, no duplicates), spacings (> 0, distinct) and row settings (the
// same keys in every row, none of them a key the study sets itself); sorts rungs up and spacings
// down. Throws lpbf::Error naming the bad value.
void validate(StudyRequest& req);

std::string study_campaign_name(const StudyRequest& req);
// The study as a list design (rung 0 once, at the finest spacing, which it ignores; rows of
// row_settings innermost: point index = (rung, spacing) index x rows + row), named
// <work dir>/study/<name>.toml in its records (nothing is written there).
Design study_design(const StudyRequest& req);

// Validates, builds the design and runs it (resuming what is in the database); returns the
// campaign's exit code (0 all cases finished, 1 failures recorded, 130 interrupted).
int run_accuracy_study(StudyRequest& req);

}  // namespace lpbf::campaign
