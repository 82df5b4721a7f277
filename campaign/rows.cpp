#include "campaign/rows.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "solver/base/error.hpp"
#include "solver/base/printable.hpp"

namespace lpbf::campaign {

RowFormat parse_row_format(const std::string& s) {
  if (s == "table") return RowFormat::Table;
  if (s == "csv") return RowFormat::Csv;
  if (s == "json") return RowFormat::Json;
  throw Error(fmt::format("--format {}: expected table, csv or json", s));
}

namespace {

std::string cell(const Stmt& s, int c, bool human) {
  switch (s.type(c)) {
    case SQLITE_NULL: return human ? "-" : "";
    case SQLITE_INTEGER: return std::to_string(s.i64(c));
    case SQLITE_FLOAT: return human ? fmt::format("{:.6g}", s.f64(c)) : fmt::format("{}", s.f64(c));
    default: return human ? printable(s.text(c)) : s.text(c);
  }
}

std::string csv_escape(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string out = "\"";
  for (char c : v) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

nlohmann::ordered_json json_cell(const Stmt& s, int c) {
  switch (s.type(c)) {
    case SQLITE_NULL: return nullptr;
    case SQLITE_INTEGER: return s.i64(c);
    case SQLITE_FLOAT: return s.f64(c);
    default: return s.text(c);
  }
}

}  // namespace

long print_rows(Stmt& s, RowFormat f, std::FILE* out) {
  const int n = s.columns();
  long rows = 0;
  if (f == RowFormat::Table) {
    std::vector<std::vector<std::string>> table;
    std::vector<std::string> head;
    for (int c = 0; c < n; ++c) head.push_back(printable(s.name(c)));
    table.push_back(head);
    while (s.step()) {
      std::vector<std::string> r;
      for (int c = 0; c < n; ++c) r.push_back(cell(s, c, true));
      table.push_back(std::move(r));
      ++rows;
    }
    std::vector<std::size_t> w(static_cast<std::size_t>(n), 0);
    for (const auto& r : table)
      for (std::size_t c = 0; c < r.size(); ++c) w[c] = std::max(w[c], std::min<std::size_t>(r[c].size(), 60));
    for (std::size_t i = 0; i < table.size(); ++i) {
      std::string line;
      for (std::size_t c = 0; c < table[i].size(); ++c) {
        auto v = table[i][c];
        if (v.size() > 60) v = v.substr(0, 57) + "...";
        line += fmt::format("{}{:<{}}", c ? "  " : "", v, w[c]);
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      fmt::print(out, "{}\n", line);
      if (i == 0) {
        std::string rule;
        for (std::size_t c = 0; c < w.size(); ++c) rule += (c ? "  " : "") + std::string(w[c], '-');
        fmt::print(out, "{}\n", rule);
      }
    }
    fmt::print(out, "({} row{})\n", rows, rows == 1 ? "" : "s");
    return rows;
  }
  if (f == RowFormat::Csv) {
    for (int c = 0; c < n; ++c) fmt::print(out, "{}{}", c ? "," : "", csv_escape(s.name(c)));
    fmt::print(out, "\n");
    while (s.step()) {
      for (int c = 0; c < n; ++c) fmt::print(out, "{}{}", c ? "," : "", csv_escape(cell(s, c, false)));
      fmt::print(out, "\n");
      ++rows;
    }
    return rows;
  }
  fmt::print(out, "[");
  while (s.step()) {
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    for (int c = 0; c < n; ++c) o[s.name(c)] = json_cell(s, c);
    fmt::print(out, "{}\n  {}", rows ? "," : "", o.dump());
    ++rows;
  }
  fmt::print(out, "{}]\n", rows ? "\n" : "");
  return rows;
}

}  // namespace lpbf::campaign
