#pragma once
// One results database holding every kind of thing `lpbf report` draws, made once per test
// executable with the fake solver: a power x speed campaign with two regimes and a case that
// fails (P = 555 W exits 1), a GP surrogate of its melt depth, a calibration on the Rosenthal
// stand-in and an accuracy study (the fake solver leaves a fields.h5 in every case).
#include <fmt/core.h>

#include "campaign/store/sqlite.hpp"
#include "tests/campaign/helpers.hpp"

namespace lpbf::report::test {

using namespace lpbf::campaign::test;

struct ProgramRun {
  int code = -1;
  std::string out, err;
};

// Any program as a child (argv[0] found on PATH), stdout and stderr collected.
inline ProgramRun run_program(const std::vector<std::string>& argv, const fs::path& dir, double timeout_s = 120) {
  campaign::SpawnSpec spec;
  spec.argv = argv;
  spec.argv[0] = argv[0].find('/') == std::string::npos ? campaign::find_program(argv[0]) : argv[0];
  spec.env = campaign::child_environment({});
  spec.cwd = dir;
  spec.stdout_file = dir / ".prog-out.txt";
  spec.stderr_file = dir / ".prog-err.txt";
  spec.timeout_s = timeout_s;
  const auto e = campaign::Child::spawn(spec).wait();
  return {e.term_signal ? 128 + e.term_signal : e.exit_code, read(spec.stdout_file), read(spec.stderr_file)};
}

struct FullDb {
  fs::path dir, db;
};

inline FullDb make_full_db() {
  FullDb f;
  f.dir = scratch("report-full");
  f.db = f.dir / "full.db";
  // Rosenthal stand-in: depth = width / 2, lack of fusion below 20 um deep, conduction above.
  const std::vector<std::pair<std::string, std::string>> env = {{"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_MODEL", "rosenthal"}};
  write_scene(f.dir);
  write(f.dir / "d.toml", design("window", "[15.0, 40.0, 100.0, 555.0]", "[0.5, 1.0, 1.5]", "jobs = 2\nretries = 0\n"));
  auto r = run_lpbf({"campaign", "run", "d.toml", "--db", f.db.string(), "--quiet"}, f.dir, env);
  EXPECT_EQ(r.code, 1) << "one case fails on purpose\n" << r.err;
  r = run_lpbf({"surrogate", "fit", "--db", f.db.string(), "--campaign", "window", "--inputs", "laser.power_W,laser.speed_m_per_s",
                "--response", "melt_depth_m", "--folds", "3", "--no-sobol"},
               f.dir, env);
  EXPECT_EQ(r.code, 0) << r.err;
  // A calibration of the absorptivity on three measured widths (made up, near A = 0.4).
  write(f.dir / "data.csv", "power_W,scan_speed_mm_s,melt_pool_width_um,read_uncertainty_um\n60,500,60,5\n120,800,75,5\n180,1000,88,5\n");
  write(f.dir / "calib.toml",
        "[calibration]\nname = \"widths\"\nscene = \"scene.toml\"\ndata = \"data.csv\"\nmode = \"direct\"\nalgorithm = \"bobyqa\"\n"
        "max_evaluations = 12\n[[calibration.parameter]]\nkey = \"material.absorptivity\"\nstart = 0.3\nbounds = [0.1, 0.9]\n"
        "[[calibration.input]]\ncolumn = \"power_W\"\nkey = \"laser.power_W\"\n"
        "[[calibration.input]]\ncolumn = \"scan_speed_mm_s\"\nkey = \"laser.speed_m_per_s\"\nscale = 1e-3\n"
        "[[calibration.target]]\ncolumn = \"melt_pool_width_um\"\nquantity = \"melt_pool.width_m\"\nscale = 1e-6\n"
        "sd_column = \"read_uncertainty_um\"\n");
  r = run_lpbf({"calibrate", "calib.toml", "--db", f.db.string(), "--jobs", "2"}, f.dir,
               {{"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_MODEL", "rosenthal"}});
  EXPECT_EQ(r.code, 0) << r.err;
  r = run_lpbf({"study", "accuracy", "scene.toml", "--db", f.db.string(), "--rungs", "0,1,2", "--spacings", "10e-6,7.5e-6,5e-6", "-q"},
               f.dir, {{"LPBF_SOLVER", fake_solver()}, {"FAKE_SOLVER_ORDER", "2"}});
  EXPECT_EQ(r.code, 0) << r.err;
  return f;
}

// Built on first use, shared by the tests of this executable.
inline const FullDb& full_db() {
  static const FullDb f = make_full_db();
  return f;
}

// `lpbf report` into dir/out; the page's text.
inline std::string report_page(const fs::path& db, const fs::path& dir, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"report", "--db", db.string(), "--out", (dir / "out").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = run_lpbf(args, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return read(dir / "out" / "index.html");
}

}  // namespace lpbf::report::test
