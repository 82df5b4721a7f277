#pragma once
// What every TOML file reader (scene, design, calibration) does the same way: parse behind the
// nesting bound, name a node by file:line, and refuse keys it does not know with a hint.
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace lpbf {

// Throws lpbf::Error "<source>:<line>: TOML syntax error: ..." (or the nesting bound's message).
toml::table parse_toml(std::string_view text, std::string_view source);

// "<source>:<line>" of a node, or `source` alone where toml++ knows no line.
std::string toml_where(std::string_view source, const toml::source_region& r);

// Every key of `table` must be in `known`; otherwise throws
// "<source>:<line>: unknown key '<prefix><key>'<context> (did you mean '...'?)".
void check_known_keys(const toml::table& table, const std::vector<std::string>& known, std::string_view source,
                      std::string_view prefix = {}, std::string_view context = {});

}  // namespace lpbf
