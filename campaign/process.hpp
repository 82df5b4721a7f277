#pragma once
// Child processes for solver runs (docs/design.md §5.2): posix_spawn into its own process group
// (no fork of the manager's SQLite or MPI state), stdio to files, a wall-clock limit enforced on
// the whole group (SIGTERM, then SIGKILL after a grace period), wait4() for CPU time and max RSS.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace lpbf::campaign {

struct SpawnSpec {
  std::vector<std::string> argv;
  std::vector<std::string> env;          // full environment, "KEY=value"
  std::filesystem::path cwd;             // empty: inherit
  std::filesystem::path stdout_file;     // empty: /dev/null
  std::filesystem::path stderr_file;
  double timeout_s = 0.0;                // 0: no limit
  double grace_s = 5.0;                  // SIGTERM -> SIGKILL
};

struct ExitInfo {
  int exit_code = -1;                    // -1 when killed by a signal
  int term_signal = 0;
  bool timed_out = false;
  double wall_s = 0.0, user_s = 0.0, sys_s = 0.0;
  long max_rss_kB = 0;
};

class Child {
 public:
  // Throws lpbf::Error if the program cannot be started (not found, not executable).
  static Child spawn(const SpawnSpec& spec);
  pid_t pid() const { return pid_; }
  // Non-blocking: the exit information once the child is gone; enforces the time limit.
  std::optional<ExitInfo> poll();
  ExitInfo wait();                       // blocking (polls with short sleeps)
  void kill_group(int sig) const;

 private:
  pid_t pid_ = -1;
  std::chrono::steady_clock::time_point start_{};
  double timeout_s_ = 0.0, grace_s_ = 5.0;
  bool term_sent_ = false, kill_sent_ = false;
};

// The current environment with `set` entries replaced/added and MPI launcher variables removed
// (a solver started from an MPI rank must not think it is part of the job); OMP_WAIT_POLICY is
// passive unless the environment or `set` names it.
std::vector<std::string> child_environment(const std::vector<std::pair<std::string, std::string>>& set);

// Run a short command and return its stdout (e.g. `solver --version`); throws on failure.
std::string capture_output(const std::vector<std::string>& argv, double timeout_s = 30.0);

// Resolve a program name through PATH like execvp would; "" if not found.
std::string find_program(const std::string& name);

// The last `max_bytes` of a text file (stderr tail for failed attempts); "" if unreadable.
std::string file_tail(const std::filesystem::path& file, std::size_t max_bytes = 2000);

// Is a process with this pid alive and started at `start_ticks` (field 22 of /proc/pid/stat)?
// Used on resume to find solver runs orphaned by a killed manager without hitting a reused pid.
bool process_alive(pid_t pid, unsigned long long start_ticks);
unsigned long long process_start_ticks(pid_t pid);  // 0 if unknown

}  // namespace lpbf::campaign
