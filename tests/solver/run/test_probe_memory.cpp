// The memory estimate at spacings whose particle count and byte total exceed what size_t holds
// (issue 19's probes 7 and 26): computed in floating point, refused with the figures right.
#include <string>
#include <utility>

#include <fmt/core.h>

#include <gtest/gtest.h>

#include "solver/base/error.hpp"
#include "solver/run/memory_estimate.hpp"
#include "solver/io/scene.hpp"
#include "tests/support/scenes.hpp"

namespace {

lpbf::core::MemoryEstimate estimate_at(const std::string& spacing_m) {
  return lpbf::core::estimate_memory(
      lpbf::io::load_scene_string(lpbf::test::PlateScene{}.toml(), "s.toml", {"numerics.spacing_m=" + spacing_m}));
}

std::string refusal(const lpbf::core::MemoryEstimate& e, double limit_bytes) {
  try {
    lpbf::core::check_memory(e, limit_bytes, "--max-memory");
  } catch (const lpbf::Error& err) {
    return err.what();
  }
  return "";
}

}  // namespace

TEST(Probe19, Item07_TheEstimateBeyondSizeTIsComputedInFloatingPoint) {
  // 0.3 x 0.2 x 0.06 mm: 3.6e21 particles at p = 1e-11 m, 1.33e17 at 3e-10 m.
  for (const auto& [p, particles] : {std::pair{"1e-11", 3.6e21}, std::pair{"3e-10", 3.6e-12 / 2.7e-29}}) {
    const auto e = estimate_at(p);
    EXPECT_NEAR(e.particles / particles, 1.0, 1e-3) << p;
    EXPECT_DOUBLE_EQ(e.total_bytes(), e.particles * e.bytes_per_particle) << p;
    const std::string msg = refusal(e, 8.0 * 1024 * 1024 * 1024);
    EXPECT_NE(msg.find("case refused before allocating anything"), std::string::npos) << msg;
    // The figures are the byte total and the count, not wrapped-around ones.
    EXPECT_NE(msg.find(fmt::format("{:.3g} bytes", e.total_bytes())), std::string::npos) << msg;
    EXPECT_NE(msg.find(fmt::format("{:.3g} particles", e.particles)), std::string::npos) << msg;
  }
}

TEST(Probe19, Item26_LimitsBelowOneMebibyteAreRefusedAndTheRefusalIsInBytes) {
  using lpbf::core::parse_memory_limit;
  for (const char* tiny : {"0.0001", "1", "1000", "1023k"}) {
    try {
      parse_memory_limit(tiny, "--max-memory");
      ADD_FAILURE() << tiny << " accepted";
    } catch (const lpbf::Error& err) {
      EXPECT_NE(std::string(err.what()).find("--max-memory: '" + std::string(tiny) + "'"), std::string::npos) << err.what();
      EXPECT_NE(std::string(err.what()).find("at least 1 MiB"), std::string::npos) << err.what();
    }
  }
  EXPECT_EQ(parse_memory_limit("1M", "--max-memory"), 1024.0 * 1024.0);
  const auto e = estimate_at("10e-6");
  const std::string msg = refusal(e, 1024.0 * 1024.0);
  EXPECT_NE(msg.find("--max-memory allows 1048576 bytes (1 MiB)"), std::string::npos) << msg;
  EXPECT_NE(msg.find(fmt::format("{:.0f} bytes", e.total_bytes())), std::string::npos) << msg;
  EXPECT_EQ(msg.find("inf"), std::string::npos) << msg;
}
