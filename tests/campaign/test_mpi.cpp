// MPI: `mpirun -np 3 lpbf campaign run` (rank 0 manages, ranks 1-2 run cases) stores the same
// cases and values as a local run of the same design.
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "campaign/process.hpp"
#include "helpers.hpp"

using namespace lpbf::campaign;
using namespace lpbf::campaign::test;

TEST(Mpi, ThreeRanksGiveTheSameRowsAsALocalRun) {
  const auto dir = scratch("mpi");
  write_scene(dir, "[powder]\nseed = 2\n");
  write(dir / "d.toml", design("m", "[100.0, 150.0, 200.0, 999]", "[0.5, 1.0]", "jobs = 2\n"));
  const auto local = run_lpbf({"campaign", "run", "d.toml", "--db", "local.db"}, dir);
  ASSERT_EQ(local.code, 0) << local.err;

  SpawnSpec spec;
  spec.argv = {find_program("mpirun"), "--oversubscribe", "--allow-run-as-root", "-np", "3", LPBF_BINARY, "campaign", "run", "d.toml",
               "--db", "mpi.db"};
  // Open MPI 4.1 unloads its MCA components (dlclose) before exit, so LeakSanitizer can neither
  // name nor suppress their process-lifetime allocations in the ranks: leak checking of the
  // campaign code is left to the local-run tests; every other ASan/UBSan check stays on here.
  const char* asan = std::getenv("ASAN_OPTIONS");
  spec.env = child_environment({{"OMPI_MCA_btl", "self,vader"},
                                {"OMPI_MCA_rmaps_base_oversubscribe", "1"},
                                {"ASAN_OPTIONS", std::string(asan ? asan : "") + ":detect_leaks=0"}});
  spec.cwd = dir;
  spec.stdout_file = dir / "mpi.out";
  spec.stderr_file = dir / "mpi.err";
  spec.timeout_s = 60;
  const auto e = Child::spawn(spec).wait();
  ASSERT_EQ(e.exit_code, 0) << read(dir / "mpi.err");

  const std::string values =
      "SELECT r.case_id, r.status, r.melt_depth_m, r.melt_width_m, r.alpha_ms, r.cooling_median_K_per_s, r.regime, "
      "r.summary_json ->> '$.melt_pool.length_m' FROM result r ORDER BY r.case_id";
  EXPECT_EQ(rows(dir / "mpi.db", values), rows(dir / "local.db", values));
  EXPECT_EQ(rows(dir / "mpi.db", "SELECT point_index, values_json, case_id FROM point ORDER BY point_index"),
            rows(dir / "local.db", "SELECT point_index, values_json, case_id FROM point ORDER BY point_index"));
  EXPECT_EQ(rows(dir / "mpi.db", "SELECT bed_id, inputs_json FROM bed"), rows(dir / "local.db", "SELECT bed_id, inputs_json FROM bed"));
  EXPECT_EQ(count(dir / "mpi.db", "SELECT count(*) FROM result"), 8);
  // The work was done by the worker ranks, handed out dynamically.
  EXPECT_EQ(count(dir / "mpi.db", "SELECT count(*) FROM attempt WHERE worker IN (1, 2)"), 8);
  EXPECT_EQ(count(dir / "mpi.db", "SELECT mpi_ranks FROM run"), 3);
}
