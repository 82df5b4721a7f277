// Fuzz `--set key=value`: each input line is one override applied to the default scene.
#include <string>
#include <string_view>
#include <vector>

#include "solver/base/error.hpp"
#include "solver/io/scene.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> sets;
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto end = text.find('\n', start);
    sets.emplace_back(text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  try {
    (void)lpbf::io::load_scene_string("", "fuzz.toml", sets);
  } catch (const lpbf::Error&) {
  }
  return 0;
}
