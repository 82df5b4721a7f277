// Fuzz the temperature-history CSV reader (`lpbf kinetics --history`): arbitrary bytes as the
// file. An accepted history must honour the documented contract (finite, T > 0, t increasing).
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "solver/base/error.hpp"
#include "solver/io/temperature_history.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto h = lpbf::io::parse_temperature_history(text, "fuzz.csv");
    if (h.t_s.size() != h.T_K.size()) std::abort();
    for (std::size_t i = 0; i < h.t_s.size(); ++i) {
      if (!std::isfinite(h.t_s[i]) || !std::isfinite(h.T_K[i]) || !(h.T_K[i] > 0.0)) std::abort();
      if (i > 0 && !(h.t_s[i] > h.t_s[i - 1])) std::abort();
    }
  } catch (const lpbf::Error&) {
  }
  return 0;
}
