#pragma once
// One unit of work handed to an executor (a solver case or a DEM bed) and what came back.
// Both travel as JSON between MPI ranks, so local and MPI runs record the same thing.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "campaign/process.hpp"
#include "campaign/store/attempt_status.hpp"

namespace lpbf::campaign {

struct Job {
  enum class Kind { Case, Bed } kind = Kind::Case;
  std::string id;                         // case id or bed id
  std::int64_t attempt_id = 0;            // attempt row (cases) ; 0 for beds
  std::vector<std::string> argv;
  std::vector<std::pair<std::string, std::string>> env;  // added to the worker's environment
  std::string workdir;
  double timeout_s = 0.0;
};

struct Artifact {
  std::string kind, path, sha256;
  std::int64_t bytes = 0;
};

struct Outcome {
  std::string id;
  std::int64_t attempt_id = 0;
  AttemptStatus status = AttemptStatus::Failed;  // ok diverged failed crashed timeout nonfinite (beds: ok failed)
  std::string reason;
  bool have_exit = false;                 // false when ingested after a manager crash
  ExitInfo exit;
  std::string stderr_tail;
  std::string summary_text;               // summary.json (cases) or stdout (beds), as written
  std::vector<Artifact> artifacts;
  std::string host;
  int worker = 0;
  pid_t pid = 0;
  unsigned long long pid_start_ticks = 0;
};

nlohmann::json to_json(const Job& j);
Job job_from_json(const nlohmann::json& j);
nlohmann::json to_json(const Outcome& o);
Outcome outcome_from_json(const nlohmann::json& j);

// Start the job's process (stdio into the work dir); the caller polls the Child.
Child start_job(const Job& job);

// Decide what a finished case or bed was, from its exit and the files in its work dir.
// `exit` is null for a case found on disk after a manager crash (only its summary is known).
Outcome classify(const Job& job, const ExitInfo* exit);

std::string hostname();

}  // namespace lpbf::campaign
