// Determinism (issue 9): the same scene gives bit-identical summary numbers for a fixed thread
// count, and agrees to 1e-9 relative across thread counts (OpenMP reductions in the solver
// are ordered per particle, so in practice the numbers are identical; 1e-9 is the stated
// contract that leaves room for reordered sums). Timing and provenance are excluded: they
// describe the run, not the result.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <unistd.h>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "tests/support/scenes.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kScene = lpbf::test::PlateScene{.power_W = 150.0,
                                                  .speed_m_per_s = std::nullopt,
                                                  .path = "[[0.05e-3, 0.1e-3], [0.25e-3, 0.1e-3]]",
                                                  .cool_down_s = 0.4e-3,
                                                  .physics = R"(["conduction", "phase_change", "radiation", "plate_sink"])"}
                               .toml();

// Dotted keys as in the results database ("melt_pool.width_m").
void flatten(const json& j, const std::string& prefix, std::map<std::string, json>& out) {
  const auto join = [&](const std::string& k) { return prefix.empty() ? k : prefix + "." + k; };
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      if (prefix.empty() && (k == "timing" || k == "provenance")) continue;
      flatten(v, join(k), out);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], join(std::to_string(i)), out);
  } else {
    out[prefix] = j;
  }
}

std::map<std::string, json> solve(const fs::path& dir, int threads) {
  const fs::path scene = dir / "scene.toml";
  if (!fs::exists(scene)) std::ofstream(scene) << kScene;
  static int run = 0;
  const fs::path out = dir / fmt::format("run-{}-{}", threads, ++run);
  fs::remove_all(out);
  const std::string cmd = fmt::format("{} solve {} --out {} --threads {} >/dev/null 2>&1", LPBF_BINARY,
                                      scene.string(), out.string(), threads);
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out / "summary.json");
  std::map<std::string, json> flat;
  flatten(json::parse(in), "", flat);
  return flat;
}

fs::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path d = fs::temp_directory_path() / fmt::format("lpbf-determinism-{}-{}", info->name(), ::getpid());
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Determinism, SameThreadCountIsBitIdentical) {
  const auto dir = temp_dir();
  for (int threads : {1, 2}) {
    const auto a = solve(dir, threads);
    const auto b = solve(dir, threads);
    ASSERT_GT(a.size(), 20u);
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [key, value] : a) EXPECT_EQ(value, b.at(key)) << key << " with " << threads << " threads";
  }
  fs::remove_all(dir);
}

TEST(Determinism, ThreadCountsAgreeWithinStatedTolerance) {
  const auto dir = temp_dir();
  const auto one = solve(dir, 1);
  const auto two = solve(dir, 2);
  ASSERT_EQ(one.size(), two.size());
  ASSERT_TRUE(one.count("melt_pool.width_m"));
  EXPECT_GT(one.at("melt_pool.width_m").get<double>(), 0.0);  // the case really melts
  for (const auto& [key, value] : one) {
    const auto& other = two.at(key);
    if (value.is_number_float() && other.is_number()) {
      const double x = value.get<double>(), y = other.get<double>();
      EXPECT_LE(std::abs(x - y), 1e-9 * std::max({std::abs(x), std::abs(y), 1e-300})) << key;
    } else {
      EXPECT_EQ(value, other) << key;
    }
  }
  fs::remove_all(dir);
}
