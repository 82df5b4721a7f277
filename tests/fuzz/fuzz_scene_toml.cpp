// Fuzz the scene parser: arbitrary bytes as a scene TOML file.
#include <string_view>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto scene = lpbf::io::load_scene_string(text, "fuzz.toml");
    // An accepted scene must survive its own canonical round trip.
    (void)lpbf::io::canonical_dump(scene);
  } catch (const lpbf::Error&) {
  }
  return 0;
}
