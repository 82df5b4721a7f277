#pragma once
// Database integrity: what `lpbf db check` verifies and `lpbf db snapshot` shares.
#include <string>
#include <vector>

namespace lpbf::campaign {

struct CheckFinding {
  std::string what;    // "integrity", "foreign_key", "artifact_missing", "artifact_checksum", "bed_missing"
  std::string detail;  // row / file and what is wrong
};

struct CheckReport {
  int schema_version = 0;
  long cases = 0, attempts = 0, results = 0, artifacts = 0;
  std::vector<CheckFinding> findings;
  bool ok() const { return findings.empty(); }
};

// integrity_check, foreign_key_check, every artifact and cached bed present on disk with the
// recorded size and SHA-256 (`verify_checksums` = false checks existence and size only).
CheckReport check_database(const std::string& path, bool verify_checksums);

// One self-contained file (VACUUM INTO: consistent even while a campaign writes, WAL folded
// in). Refuses to overwrite an existing file.
void snapshot_database(const std::string& path, const std::string& out_path);

}  // namespace lpbf::campaign
