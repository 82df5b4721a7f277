// The up-front memory estimate (solver/run/memory_estimate.hpp) against what a run really
// allocates (the process's resident set), and `lpbf solve` refusing a case that cannot fit or
// failing cleanly when the disk fills while it writes.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/run/memory_estimate.hpp"
#include "solver/run/simulation.hpp"
#include "solver/io/scene.hpp"
#include "tests/support/scenes.hpp"
#include "tests/support/scratch.hpp"

namespace {

const std::string kPlate = lpbf::test::PlateScene{.size_x_m = 0.7e-3,
                                                   .size_y_m = 0.36e-3,
                                                   .plate_thickness_m = 100e-6,
                                                   .path = "[[0.1e-3, 0.18e-3], [0.6e-3, 0.18e-3]]",
                                                   .cool_down_s = std::nullopt,
                                                   .spacing_m = 5e-6}
                               .toml();

std::size_t resident_bytes() {
  std::ifstream in("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

int run_shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

nlohmann::json read_json(const std::filesystem::path& f) {
  std::ifstream in(f);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(MemoryEstimate, ParticleCountIsExactOnAPlateAndBytesMatchTheResidentSet) {
  // 140 x 72 x 20 = 201 600 particles at p = 5 um, thermal + kinetics: ~0.2 GB, large enough
  // that the resident-set growth is the run's own arrays and not allocator noise.
  const auto scene = lpbf::io::load_scene_string(kPlate, "plate.toml");
  const auto e = lpbf::core::estimate_memory(scene);
  const std::size_t before = resident_bytes();
  lpbf::core::Simulation sim(scene);
  const std::size_t grown = resident_bytes() - before;
  EXPECT_EQ(e.particles, sim.state().particles.n);
  EXPECT_EQ(e.particles, 140u * 72u * 20u);
  // Every registered array is inside the estimate (the registry is what the modules allocated).
  EXPECT_LT(sim.state().particles.registry.total_bytes(), e.total_bytes());
#if defined(__SANITIZE_ADDRESS__)
  // ASan's redzones, shadow memory and quarantine grow the resident set beyond the arrays.
  GTEST_SKIP() << "resident-set growth is not the run's arrays under AddressSanitizer";
#endif
  const double ratio = double(e.total_bytes()) / double(grown);
  RecordProperty("estimate_over_resident", std::to_string(ratio));
  EXPECT_GT(ratio, 0.75) << e.total_bytes() << " B estimated, resident set grew by " << grown << " B";
  EXPECT_LT(ratio, 1.5) << e.total_bytes() << " B estimated, resident set grew by " << grown << " B";
}

TEST(MemoryEstimate, ModulesLeftOutCostNothingInTheEstimate) {
  const auto full = lpbf::core::estimate_memory(lpbf::io::load_scene_string(kPlate, "plate.toml"));
  const auto bare = lpbf::core::estimate_memory(
      lpbf::io::load_scene_string(kPlate, "plate.toml", {"physics.enable=[\"conduction\"]"}));
  EXPECT_EQ(full.particles, bare.particles);
  EXPECT_LT(bare.bytes_per_particle, full.bytes_per_particle);
  // Halving the spacing multiplies the count by 8 (p^-3).
  const auto fine = lpbf::core::estimate_memory(
      lpbf::io::load_scene_string(kPlate, "plate.toml", {"numerics.spacing_m=2.5e-6"}));
  EXPECT_EQ(fine.particles, 8 * full.particles);
}

TEST(MemoryEstimate, ByteSizesParseAndGarbageIsRejected) {
  using lpbf::core::parse_byte_size;
  EXPECT_EQ(parse_byte_size("123456", "t"), 123456u);
  EXPECT_EQ(parse_byte_size("800k", "t"), 800u * 1024u);
  EXPECT_EQ(parse_byte_size("500M", "t"), 500u * 1024u * 1024u);
  EXPECT_EQ(parse_byte_size("1.5GiB", "t"), std::size_t(1.5 * 1024 * 1024 * 1024));
  EXPECT_EQ(parse_byte_size("24 GB", "t"), std::size_t(24) * 1024 * 1024 * 1024);
  for (const char* bad : {"", "G", "-1G", "0", "12 parsecs", "nan", "1e30T"})
    EXPECT_THROW(parse_byte_size(bad, "--max-memory"), lpbf::Error) << bad;
  try {
    parse_byte_size("lots", "--max-memory");
  } catch (const lpbf::Error& err) {
    EXPECT_NE(std::string(err.what()).find("--max-memory: 'lots' is not a memory size"), std::string::npos);
  }
}

TEST(MemoryEstimate, SolveRefusesACaseThatCannotFitBeforeAllocating) {
  const auto dir = lpbf::test::scratch_path("max_memory");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "plate.toml") << kPlate;
  const std::string out = (dir / "out").string();
  const std::string cmd = std::string(LPBF_BINARY) + " solve " + (dir / "plate.toml").string() + " --out " + out +
                          " --max-memory 50M 2> " + (dir / "err.txt").string();
  EXPECT_EQ(run_shell(cmd), 2);
  std::ifstream err(dir / "err.txt");
  const std::string msg((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(msg.find("case refused before allocating anything"), std::string::npos) << msg;
  EXPECT_NE(msg.find("201600 particles"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Coarsen numerics.spacing_m"), std::string::npos) << msg;
  EXPECT_EQ(read_json(out + "/summary.json")["status"], "failed");
  EXPECT_FALSE(std::filesystem::exists(out + "/fields.h5"));
  // A garbage limit is a usage error naming the option.
  EXPECT_EQ(run_shell(std::string(LPBF_BINARY) + " solve " + (dir / "plate.toml").string() + " --out " + out +
                      " --max-memory plenty 2>/dev/null"),
            2);
  std::filesystem::remove_all(dir);
}

TEST(MemoryEstimate, AFullDiskWhileWritingSnapshotsFailsTheCaseCleanly) {
  // A file-size limit stands for a full disk: writes past it fail with EFBIG (SIGXFSZ ignored).
  const auto dir = lpbf::test::scratch_path("full_disk");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "small.toml") << lpbf::test::PlateScene{.cool_down_s = 0.1e-3,
                                                              .snapshots_s = "[0.05e-3, 0.1e-3, 0.2e-3, 0.3e-3]",
                                                              .physics = R"(["conduction"])"}
                                           .toml();
  const std::string out = (dir / "out").string();
  const int code = run_shell("ulimit -f 64; trap '' XFSZ; " + std::string(LPBF_BINARY) + " solve " +
                             (dir / "small.toml").string() + " --out " + out + " 2> " + (dir / "err.txt").string());
  std::ifstream err(dir / "err.txt");
  const std::string msg((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(code, 0) << msg;
  EXPECT_EQ(code, 5) << msg;   // failed during the run, not bad input
  EXPECT_NE(msg.find("fields.h5"), std::string::npos) << msg;
  const auto summary = read_json(out + "/summary.json");   // small: fits under the limit
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_NE(summary["reason"].get<std::string>().find("fields.h5"), std::string::npos);
  std::filesystem::remove_all(dir);
}
