// Fuzz the measured-data CSV reader: arbitrary bytes as the file, then every cell read as a
// number (each either a finite value, empty, or a clear error naming line and column).
#include <string_view>

#include "campaign/calibrate/measured_data.hpp"
#include "solver/base/error.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto t = lpbf::calibrate::MeasuredTable::parse(text, "fuzz.csv");
    for (std::size_t r = 0; r < t.rows(); ++r)
      for (std::size_t c = 0; c < t.columns().size(); ++c) {
        try {
          (void)t.number(r, c);
        } catch (const lpbf::Error&) {
        }
      }
  } catch (const lpbf::Error&) {
  }
  return 0;
}
