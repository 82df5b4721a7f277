#pragma once
// Shared by the campaign tests: a scratch directory, the lpbf binary run as a child process
// (exit code, stdout, stderr), and read-only SQL on a results database.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "campaign/process.hpp"
#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign::test {

namespace fs = std::filesystem;

inline std::string fake_solver() { return std::string(LPBF_SOURCE_DIR) + "/tests/campaign/fake_solver.sh"; }

inline fs::path scratch(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("lpbf-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

inline std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct RunResult {
  int code = -1;
  std::string out, err;
};

// Run build/lpbf with `args` (and extra environment), wait, collect output.
inline RunResult run_lpbf(const std::vector<std::string>& args, const fs::path& dir,
                      const std::vector<std::pair<std::string, std::string>>& env = {}) {
  SpawnSpec spec;
  spec.argv = {LPBF_BINARY};
  spec.argv.insert(spec.argv.end(), args.begin(), args.end());
  spec.env = child_environment(env);
  spec.cwd = dir;
  spec.stdout_file = dir / ".out.txt";
  spec.stderr_file = dir / ".err.txt";
  // A guard against a hung command, not a time test: the sanitizer build's direct-mode solver
  // calibration takes 93 s alone and 131 s on a loaded machine.
  spec.timeout_s = 400;
  const auto e = Child::spawn(spec).wait();
  return {e.term_signal ? 128 + e.term_signal : e.exit_code, read(spec.stdout_file), read(spec.stderr_file)};
}

// The rows of a query as text "a|b|c" lines (doubles with 17 digits, so equal text = equal value).
inline std::vector<std::string> rows(const fs::path& db, const std::string& sql) {
  Db d(db.string(), Db::Mode::ReadOnly);
  Stmt s(d, sql);
  std::vector<std::string> out;
  while (s.step()) {
    std::string r;
    for (int c = 0; c < s.columns(); ++c) {
      if (c) r += "|";
      if (s.is_null(c)) r += "NULL";
      else if (s.type(c) == 2) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", s.f64(c));
        r += buf;
      } else r += s.text(c);
    }
    out.push_back(r);
  }
  return out;
}

inline long count(const fs::path& db, const std::string& sql) {
  Db d(db.string(), Db::Mode::ReadOnly);
  return d.scalar_int(sql);
}

// -1 while the database or its tables do not exist yet (a manager is still starting).
inline long try_count(const fs::path& db, const std::string& sql) {
  if (!fs::exists(db)) return -1;
  try {
    return count(db, sql);
  } catch (const std::exception&) {
    return -1;
  }
}

// A bare-plate base scene and a design over power x speed driven by the fake solver.
inline void write_scene(const fs::path& dir, const std::string& extra = "") {
  write(dir / "scene.toml", "[laser]\npower_W = 100.0\nspeed_m_per_s = 0.6\n[numerics]\nspacing_m = 10e-6\n" + extra);
}

inline std::string design(const std::string& name, const std::string& powers, const std::string& speeds,
                          const std::string& execution = "") {
  return "[campaign]\nname = \"" + name + "\"\nscene = \"scene.toml\"\n[[factor]]\nkey = \"laser.power_W\"\nlevels = " + powers +
         "\n[[factor]]\nkey = \"laser.speed_m_per_s\"\nlevels = " + speeds + "\n[sampling]\nmethod = \"grid\"\n[execution]\nsolver = [\"" +
         fake_solver() + "\"]\n" + execution;
}

// A finished fake-solver campaign `campaign` over power x speed (jobs = 2) into `db` in a new
// scratch directory `dir_name`: data for the readers, surrogates and refusals under test.
inline fs::path finished_campaign(const std::string& dir_name, const std::string& campaign, const std::string& db,
                                  const std::string& powers, const std::string& speeds) {
  const auto dir = scratch(dir_name);
  write_scene(dir);
  write(dir / "d.toml", design(campaign, powers, speeds, "jobs = 2\n"));
  const auto r = run_lpbf({"campaign", "run", "d.toml", "--db", db, "--quiet"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return dir;
}

}  // namespace lpbf::campaign::test
