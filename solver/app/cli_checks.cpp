#include "solver/app/cli_checks.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <system_error>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::app {

namespace {

// CLI11 calls a validator with the raw text; returning "" accepts it. Refusals throw instead of
// returning a message, so CLI11 does not rewrap the text.
CLI::Option* add_check(CLI::Option* o, std::string description, std::function<void(const std::string&)> check) {
  return o->check(CLI::Validator(
      [check = std::move(check)](std::string& value) {
        check(value);
        return std::string();
      },
      std::move(description)));
}

}  // namespace

CLI::Option* existing_file(CLI::Option* o, std::string what) {
  return add_check(o, "FILE", [what = std::move(what)](const std::string& value) {
    std::error_code ec;
    const auto st = std::filesystem::status(value, ec);
    if (value.empty() || st.type() == std::filesystem::file_type::not_found)
      throw Error(fmt::format("{} '{}' does not exist", what, value));
    if (st.type() == std::filesystem::file_type::directory)
      throw Error(fmt::format("{} '{}' is a directory, not a file", what, value));
    if (ec) throw Error(fmt::format("{} '{}' cannot be read: {}", what, value, ec.message()));
  });
}

CLI::Option* whole_number(CLI::Option* o, long long min, long long max) {
  const std::string name = o->get_name();
  const std::string expected = max == std::numeric_limits<long long>::max()
                                   ? fmt::format("a whole number >= {}", min)
                                   : fmt::format("a whole number from {} to {}", min, max);
  return add_check(o, "INT", [name, expected, min, max](const std::string& value) {
    long long v = 0;
    const auto* end = value.data() + value.size();
    const auto [ptr, ec] = std::from_chars(value.data(), end, v);
    if (ec != std::errc() || ptr != end || v < min || v > max)
      throw Error(fmt::format("{}: expected {}, got '{}'", name, expected, value));
  });
}

CLI::Option* number_at_least(CLI::Option* o, double min) {
  const std::string name = o->get_name();
  return add_check(o, "NUMBER", [name, min](const std::string& value) {
    double v = 0.0;
    const auto* end = value.data() + value.size();
    const auto [ptr, ec] = std::from_chars(value.data(), end, v);
    if (ec != std::errc() || ptr != end || !std::isfinite(v) || v < min)
      throw Error(fmt::format("{}: expected a number >= {}, got '{}'", name, min, value));
  });
}

CLI::Option* one_of(CLI::Option* o, std::vector<std::string> choices) {
  const std::string name = o->get_name();
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  return add_check(o, "{" + list + "}", [name, list, choices = std::move(choices)](const std::string& value) {
    for (const auto& c : choices)
      if (c == value) return;
    throw Error(fmt::format("{}: expected one of {}, got '{}'", name, list, value));
  });
}

}  // namespace lpbf::app
