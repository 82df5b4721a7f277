#pragma once
// `campaign run` / `campaign extend`: expand the design, register points and cases, recover
// what a killed manager left, build the beds, run the cases on an executor, ingest outcomes.
// Writes only through a CampaignStore.
#include <filesystem>
#include <string>
#include <vector>

#include "campaign/design.hpp"
#include "campaign/executor.hpp"
#include "campaign/store/campaign_store.hpp"

namespace lpbf::campaign {

struct RunRequest {
  std::filesystem::path design_file;
  std::string db;
  int jobs = 0;                                  // 0: design's [execution] jobs, else 1
  bool dry_run = false;
  bool retry_failed = false;                     // give exhausted failures another round
  std::vector<std::filesystem::path> points;     // --points CSV files (list points)
  bool extend = false;                           // add a batch of points to an existing campaign
  int extend_samples = 0;                        // lhs/sobol: this many new samples
  std::filesystem::path work_dir;                // default: <db file name>.cases next to the db
  bool quiet = false;                            // no progress line
};

struct SolverInfo {
  std::vector<std::string> command;              // program + fixed arguments
  std::string program;                           // resolved path of command[0]
  std::string identity;                          // first line of `command --version`
  std::string binary_sha256;
};

// LPBF_SOLVER (space-separated) > [execution] solver > this lpbf binary.
SolverInfo resolve_solver(const Design& d);

// Points given besides the design's own (a --points CSV, or a batch built in memory).
struct PointBatch {
  std::string origin;                            // names the points in messages ("extra.csv")
  std::vector<Point> points;
  std::string digest;                            // SHA-256 of their source, part of the design's fingerprint
};

// What a run is asked to do, with the design and the store given in memory.
struct RunOptions {
  SolverInfo solver;
  std::string db_label;                          // how messages name the database
  std::string design_label;                      // how messages name the design ("" : its file)
  std::filesystem::path work_dir;                // case work dirs and beds ("" with a file: <db>.cases)
  int jobs = 0;                                  // local pool: 0 = design's [execution] jobs, else 1
  bool retry_failed = false;
  bool extend = false;
  int extend_samples = 0;
  bool quiet = false;
};

// Runs `d` (and `points`) into `store` on `executor`: registers the batch (or checks it is the
// one registered), recovers what a killed manager left, builds beds, runs the cases not yet
// finished, ingests outcomes. Returns 0 all cases finished, 1 failures recorded or run
// aborted, 130 interrupted. Throws lpbf::Error, with nothing written, for bad input.
int run_campaign(const Design& d, const std::vector<PointBatch>& points, const RunOptions& options, CampaignStore& store,
                 Executor& executor);

// The same into the database file `db`: takes its writer lock, refuses bad input before the
// file is opened for writing, and runs on a local pool when `executor` is null. `dry_run`
// prints the planned points instead (and writes nothing).
int run_campaign(const Design& d, const std::vector<PointBatch>& points, const RunOptions& options, const std::string& db,
                 Executor* executor, bool dry_run = false);

// The verb's file form: loads the design and its --points files and runs them into req.db.
int run_campaign(const RunRequest& req, Executor* executor);

// The verb's entry point: runs as MPI manager/worker when launched by mpirun, locally otherwise.
int campaign_run_main(const RunRequest& req);

}  // namespace lpbf::campaign
