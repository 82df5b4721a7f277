#pragma once
// Wall-clock durations for progress lines and status tables: "42s", "3m05s", "1h02m" (rounded to
// whole seconds; "?" for a negative or non-finite value).
#include <string>

namespace lpbf {

std::string duration_text(double seconds);

}  // namespace lpbf
