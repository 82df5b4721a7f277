#pragma once
// The typed columns of the `result` table and where each comes from in summary.json
// (DESIGN.md "Data contracts"). One table, used by ingestion, the views and the tests.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lpbf::campaign {

struct SummaryColumn {
  const char* column;
  char type;                          // 'R' real, 'I' integer, 'T' text, 'J' JSON text
  std::vector<const char*> pointers;  // JSON pointers, first present wins
  bool required_when_ok;              // a null/absent value in an "ok" summary is an error
};

const std::vector<SummaryColumn>& summary_columns();

// Checks an "ok" summary for required quantities; returns "" or what is missing/non-finite.
// `nonfinite` is set when the problem is a null (how JSON writers spell NaN/Inf).
std::string check_summary(const nlohmann::json& summary, bool& nonfinite);

// The value of a column in a summary (null if absent).
nlohmann::json summary_value(const nlohmann::json& summary, const SummaryColumn& c);

}  // namespace lpbf::campaign
