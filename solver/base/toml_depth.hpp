#pragma once
// A nesting bound checked before toml++ sees a file: toml++ recurses once per level while it
// parses and frees a document. It stops arrays and inline tables at 256 levels itself, but not
// dotted keys: a header [a.b.c...] of 300 000 parts overflows the stack (SIGSEGV).
#include <string_view>

namespace lpbf {

inline constexpr int kMaxTomlNesting = 256;

// Throws lpbf::Error "<source>:<line>: TOML syntax error: nested more than 256 levels ..." when
// brackets/braces or the parts of one dotted key nest deeper than kMaxTomlNesting.
void check_toml_nesting(std::string_view text, std::string_view source);

}  // namespace lpbf
