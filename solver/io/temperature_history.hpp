#pragma once
// Temperature-history CSV (`lpbf kinetics --history`): header `t_s,T_K`, one row per point,
// time strictly increasing, finite values, T > 0. Errors name file:row and what was expected.
#include <filesystem>
#include <string_view>
#include <vector>

namespace lpbf::io {

struct TemperatureHistory {
  std::vector<double> t_s, T_K;
};

TemperatureHistory read_temperature_history(const std::filesystem::path& file);
// Same from text; `source` names the file in messages.
TemperatureHistory parse_temperature_history(std::string_view text, std::string_view source);

}  // namespace lpbf::io
