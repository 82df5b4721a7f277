// Fuzz the calibration file parser: arbitrary bytes as a calibration TOML (the measured-data
// file it names is not read here; fuzz_measured_csv covers that parser).
#include <string_view>

#include "campaign/calibrate/calibration_file.hpp"
#include "solver/base/error.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)lpbf::calibrate::parse_calibration(text, "/fuzz/calibration.toml");
  } catch (const lpbf::Error&) {
  }
  return 0;
}
