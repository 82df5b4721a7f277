#include "solver/base/toml_reader.hpp"

#include <algorithm>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/base/spelling.hpp"
#include "solver/base/toml_depth.hpp"

namespace lpbf {

toml::table parse_toml(std::string_view text, std::string_view source) {
  check_toml_nesting(text, source);
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& err) {
    throw Error(fmt::format("{}:{}: TOML syntax error: {}", source, err.source().begin.line, err.description()));
  }
}

std::string toml_where(std::string_view source, const toml::source_region& r) {
  return r.begin.line ? fmt::format("{}:{}", source, r.begin.line) : std::string(source);
}

void check_known_keys(const toml::table& table, const std::vector<std::string>& known, std::string_view source,
                      std::string_view prefix, std::string_view context) {
  for (const auto& [k, v] : table) {
    const std::string key(k.str());
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    throw Error(fmt::format("{}: unknown key '{}{}'{}{}", toml_where(source, v.source()), prefix, key, context,
                            did_you_mean(key, known)));
  }
}

}  // namespace lpbf
