// Fuzz the campaign design parser: arbitrary bytes as a design TOML. The design is anchored in
// a private directory holding one valid base scene, `scene.toml`, so inputs that name it reach
// the factor, sampler, constraint and execution parsing behind the scene lookup.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string_view>

#include "campaign/design.hpp"
#include "solver/base/error.hpp"
#include "tests/fuzz/fuzz_target.hpp"

namespace {
const std::filesystem::path& anchor() {
  static const std::filesystem::path file = [] {
    const auto dir = std::filesystem::temp_directory_path() / ("lpbf_fuzz_design_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "scene.toml") << "[laser]\npower_W = 150.0\nspeed_m_per_s = 0.8\n";
    return dir / "design.toml";
  }();
  return file;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)lpbf::campaign::parse_design(text, anchor());
  } catch (const lpbf::Error&) {
  }
  return 0;
}
