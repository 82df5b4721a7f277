#pragma once
// Small HTML builders shared by the report's sections: escaped text, tables, sections that say
// in one line what the database does not hold, numbers with their display unit.
#include <optional>
#include <string>
#include <vector>

namespace lpbf::report {

std::string esc(const std::string& text);  // HTML/XML escaping

// Cells are HTML (escape text with esc()); a row shorter than the head is padded; a head of
// empty strings gives a table without a header row.
class Table {
 public:
  explicit Table(std::vector<std::string> head, std::string css_class = "");
  Table& row(std::vector<std::string> cells);
  bool empty() const { return rows_.empty(); }
  std::string html() const;

 private:
  std::vector<std::string> head_;
  std::vector<std::vector<std::string>> rows_;
  std::string class_;
};

// <section id="ID"><h2>TITLE</h2>BODY</section>
std::string section(const std::string& id, const std::string& title, const std::string& body);
// The one line a section shows when the database holds nothing for it.
std::string absent(const std::string& text);
std::string details(const std::string& summary_text, const std::string& body_html);
std::string pre(const std::string& text);

// scale * v in fmt `spec`, or "-" when absent or not finite.
std::string number(const std::optional<double>& v, const char* spec = "{:.4g}", double scale = 1.0);

// How a stored SI quantity is shown: melt_pool.depth_m -> x 1e6, "µm", "melt_pool.depth".
struct DisplayUnit {
  double scale = 1.0;
  std::string unit;   // "" when dimensionless or unknown
  std::string label;  // the name without its unit suffix, then " [unit]"
};
DisplayUnit display_unit(const std::string& quantity);

// The regimes the solver reports (solver/metrics/summary.cpp) with fixed colours, so every plot
// of one page agrees; anything else gets grey.
std::string regime_colour(const std::string& regime);

}  // namespace lpbf::report
