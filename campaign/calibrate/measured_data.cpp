#include "campaign/calibrate/measured_data.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <fmt/core.h>

#include "solver/base/error.hpp"
#include "solver/base/spelling.hpp"
#include "solver/io/text_file.hpp"

namespace lpbf::calibrate {

namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

std::vector<std::string> split_fields(const std::string& line, const std::string& where) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"' && trim(field).empty()) {
      quoted = was_quoted = true;
      field.clear();
    } else if (c == ',') {
      out.push_back(was_quoted ? field : trim(field));
      field.clear();
      was_quoted = false;
    } else {
      field += c;
    }
  }
  if (quoted) throw Error(fmt::format("{}: unterminated quoted field", where));
  out.push_back(was_quoted ? field : trim(field));
  return out;
}

}  // namespace

MeasuredTable MeasuredTable::read_csv(const std::filesystem::path& file) {
  return parse(io::read_text_file(file, "measured-data file"), file.string());
}

MeasuredTable MeasuredTable::parse(std::string_view text, std::string source) {
  MeasuredTable t;
  t.source_ = std::move(source);
  std::istringstream in{std::string(io::strip_utf8_bom(text))};
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    const std::string where = fmt::format("{}:{}", t.source_, number);
    auto fields = split_fields(line, where);
    if (t.columns_.empty()) {
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i].empty()) throw Error(fmt::format("{}: header column {} has no name", where, i + 1));
        for (std::size_t j = 0; j < i; ++j)
          if (fields[j] == fields[i]) throw Error(fmt::format("{}: column '{}' appears twice in the header", where, fields[i]));
      }
      t.columns_ = std::move(fields);
      continue;
    }
    if (fields.size() != t.columns_.size())
      throw Error(fmt::format("{}: row has {} fields, the header has {} columns", where, fields.size(), t.columns_.size()));
    t.cells_.push_back(std::move(fields));
    t.lines_.push_back(number);
  }
  if (t.columns_.empty()) throw Error(fmt::format("{}: no header row (the file is empty)", t.source_));
  if (t.cells_.empty()) throw Error(fmt::format("{}: no data rows below the header", t.source_));
  return t;
}

std::size_t MeasuredTable::column(std::string_view name, std::string_view origin) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  const std::string hint = closest_word(name, columns_);
  std::string all;
  for (const auto& c : columns_) all += (all.empty() ? "" : ", ") + c;
  throw Error(fmt::format("{}: {} has no column '{}'{}; its columns are: {}", origin, source_, name,
                          did_you_mean(hint), all));
}

std::optional<double> MeasuredTable::number(std::size_t row, std::size_t col) const {
  const std::string& s = cells_[row][col];
  if (s.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
    throw Error(fmt::format("{}:{}: column '{}': '{}' is not a finite number", source_, lines_[row], columns_[col], s));
  return v;
}

}  // namespace lpbf::calibrate
