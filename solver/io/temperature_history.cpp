#include "solver/io/temperature_history.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/io/text_file.hpp"

namespace lpbf::io {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && ptr == s.data() + s.size();
}

}  // namespace

TemperatureHistory parse_temperature_history(std::string_view text, std::string_view source) {
  text = strip_utf8_bom(text);
  TemperatureHistory h;
  std::size_t row = 0;
  bool header = false;
  while (!text.empty()) {
    const auto nl = text.find('\n');
    const std::string_view raw = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    ++row;
    const std::string_view line = trim(raw);
    if (line.empty()) continue;
    if (!header) {
      if (line != "t_s,T_K")
        throw Error(fmt::format("{}:{}: expected the header 't_s,T_K', got '{}'", source, row, line));
      header = true;
      continue;
    }
    const auto comma = line.find(',');
    if (comma == std::string_view::npos || line.find(',', comma + 1) != std::string_view::npos)
      throw Error(fmt::format("{}:{}: expected two comma-separated numbers t_s,T_K, got '{}'", source, row, line));
    double t = 0, T = 0;
    if (!parse_double(line.substr(0, comma), t) || !std::isfinite(t))
      throw Error(fmt::format("{}:{}: t_s '{}' is not a finite number", source, row, trim(line.substr(0, comma))));
    if (!parse_double(line.substr(comma + 1), T) || !std::isfinite(T))
      throw Error(fmt::format("{}:{}: T_K '{}' is not a finite number", source, row, trim(line.substr(comma + 1))));
    if (!(T > 0)) throw Error(fmt::format("{}:{}: T_K = {} must be > 0 (kelvin)", source, row, T));
    if (!h.t_s.empty() && !(t > h.t_s.back()))
      throw Error(fmt::format("{}:{}: t_s = {} must be greater than the previous row's {} (time strictly increasing)",
                              source, row, t, h.t_s.back()));
    h.t_s.push_back(t);
    h.T_K.push_back(T);
    h.line.push_back(row);
  }
  if (!header) throw Error(fmt::format("{}: empty file: expected the header 't_s,T_K' and at least two rows", source));
  if (h.t_s.size() < 2)
    throw Error(fmt::format("{}: expected at least two data rows after the header, got {}", source, h.t_s.size()));
  return h;
}

TemperatureHistory read_temperature_history(const std::filesystem::path& file) {
  return parse_temperature_history(read_text_file(file, "temperature history"), file.string());
}

}  // namespace lpbf::io
