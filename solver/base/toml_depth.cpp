#include "solver/base/toml_depth.hpp"

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf {

namespace {

// Index just past the string starting at text[i] (a quote), counting the newlines it spans.
// An unterminated string ends the scan; toml++ reports it.
std::size_t skip_string(std::string_view text, std::size_t i, int& line) {
  const char q = text[i];
  const std::string_view close = q == '"' ? std::string_view("\"\"\"") : std::string_view("'''");
  const bool multi = text.substr(i, 3) == close;
  const std::string_view end = multi ? close : close.substr(0, 1);
  for (i += end.size(); i < text.size(); ++i) {
    const char c = text[i];
    if (q == '"' && c == '\\') {
      ++i;  // the escaped character; a line-ending backslash escapes a newline
      if (i < text.size() && text[i] == '\n') ++line;
      continue;
    }
    if (c == '\n') {
      if (!multi) return i;
      ++line;
    }
    if (text.substr(i, end.size()) == end) {
      i += end.size();
      // """a""""" ends with up to two quotes of content before the closing three
      for (int k = 0; multi && k < 2 && i < text.size() && text[i] == q; ++k) ++i;
      return i;
    }
  }
  return i;
}

}  // namespace

void check_toml_nesting(std::string_view text, std::string_view source) {
  int line = 1, depth = 0, dots = 0;
  const auto too_deep = [&] {
    throw Error(fmt::format("{}:{}: TOML syntax error: nested more than {} levels deep (arrays, inline tables or the "
                            "parts of one dotted key)",
                            source, line, kMaxTomlNesting));
  };
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '"' || c == '\'') {
      i = skip_string(text, i, line);  // a quoted key part keeps the dotted chain going
      continue;
    }
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    if (c == '[' || c == '{') {
      if (++depth > kMaxTomlNesting) too_deep();
      dots = 0;
    } else if (c == ']' || c == '}') {
      depth = depth > 0 ? depth - 1 : 0;
      dots = 0;
    } else if (c == '.') {
      if (++dots > kMaxTomlNesting) too_deep();
    } else if (c == '\n') {
      ++line;
      dots = 0;
    } else if (c == '=' || c == ',') {
      dots = 0;
    }
    ++i;
  }
}

}  // namespace lpbf
