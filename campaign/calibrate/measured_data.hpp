#pragma once
// A measured-data CSV (header row of column names, one measurement per row; '#' lines and
// blank lines skipped; fields may be double-quoted). Errors name the file, line and column.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lpbf::calibrate {

class MeasuredTable {
 public:
  static MeasuredTable read_csv(const std::filesystem::path& file);
  static MeasuredTable parse(std::string_view text, std::string source);

  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return cells_.size(); }
  const std::string& source() const { return source_; }
  int line_of(std::size_t row) const { return lines_[row]; }

  // Index of a column; throws "source: no column 'x' (did you mean 'y'?); columns are ...",
  // prefixed by `origin` (the calibration file line that asked for it).
  std::size_t column(std::string_view name, std::string_view origin) const;
  // The cell as a finite number; nullopt if the cell is empty; throws "source:line: column
  // 'x': 'abc' is not a number" otherwise.
  std::optional<double> number(std::size_t row, std::size_t column) const;
  const std::string& text(std::size_t row, std::size_t column) const { return cells_[row][column]; }

 private:
  std::string source_;
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> cells_;
  std::vector<int> lines_;
};

}  // namespace lpbf::calibrate
