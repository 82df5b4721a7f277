// `lpbf`: one executable, git-style verbs (docs/design.md). Errors go to stderr with a non-zero exit.
#include <hdf5.h>

#include <cstdio>
#include <exception>

#include <fmt/core.h>

#include "lpbf_version.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"
#include "solver/base/printable.hpp"

int main(int argc, char** argv) {
  // No HDF5 atexit clean-up: after a failed write (disk full) HDF5 1.10 keeps the file open and
  // its exit handler crashes closing it again, turning a clean "write failed" into a SIGSEGV.
  // The OS releases everything at exit anyway. Must precede every other HDF5 call.
  H5dont_atexit();
  // HDF5 prints its whole error stack on every failed call; our messages name the file instead.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  CLI::App app{"lpbf: laser powder bed fusion of Ti-6Al-4V (DEM bed, SPH heat and melt, phase kinetics)\n"
               "and the campaign engine that sweeps, stores, fits and calibrates it."};
  app.set_version_flag("--version", fmt::format("lpbf {} ({})", lpbf::kVersion, lpbf::kGitDescribe));
  app.require_subcommand(1);

  lpbf::app::register_scene(app);
  lpbf::app::register_solve(app);
  lpbf::app::register_kinetics(app);
  lpbf::app::register_campaign(app);
  lpbf::app::register_query(app);
  lpbf::app::register_export(app);
  lpbf::app::register_db(app);
  lpbf::app::register_surrogate(app);
  lpbf::app::register_calibrate(app);
  lpbf::app::register_study(app);
  lpbf::app::register_bed(app);
  lpbf::app::register_report(app);
  lpbf::app::register_paths(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Help, version and a verb's own exit code (CLI::RuntimeError) keep CLI11's handling; every
    // other parse error is bad input.
    if (e.get_exit_code() == 0 || e.get_name() == "RuntimeError") return app.exit(e);
    std::fprintf(stderr, "lpbf: error: %s (see lpbf --help)\n", e.what());
    return 2;
  } catch (const lpbf::Error& e) {
    std::fprintf(stderr, "lpbf: error: %s\n", lpbf::printable_lines(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lpbf: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
