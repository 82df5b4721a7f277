#include "campaign/store/window_query.hpp"

#include <algorithm>
#include <cctype>
#include <set>

#include <fmt/core.h>

#include "campaign/store/database.hpp"
#include "solver/base/error.hpp"
#include "solver/base/spelling.hpp"
#include "solver/io/scene_schema.hpp"

namespace lpbf::campaign {

namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}


std::string unquote(const std::string& c) { return c.size() > 1 && c.front() == '"' ? c.substr(1, c.size() - 2) : c; }

}  // namespace

std::string window_sql(const std::string& cond, const std::vector<std::string>& columns, const std::string& campaign) {
  static const std::set<std::string> words = {"and", "or", "not", "between", "is", "null", "like", "in"};
  std::set<std::string> known(columns.begin(), columns.end());
  std::string where;
  std::vector<std::string> used;
  std::size_t i = 0;
  while (i < cond.size()) {
    const char c = cond[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      where += ' ';
      ++i;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const auto start = i;
      while (i < cond.size() && (std::isalnum(static_cast<unsigned char>(cond[i])) || cond[i] == '_' || cond[i] == '.')) ++i;
      const std::string word = cond.substr(start, i - start);
      if (words.count(lower(word))) {
        where += word;
        continue;
      }
      // Dotted scene keys map to the view's column for them (laser.power_W -> power_W).
      std::string col = word.find('.') != std::string::npos && io::find_scene_key(word) ? view_column_for(word) : word;
      if (!known.count(unquote(col))) {
        const auto best = closest_word(word, columns);
        throw Error(fmt::format("--window: '{}' is not a column of the results view{}", word,
                                best.empty() ? " (lpbf query --db F.db \"SELECT * FROM results LIMIT 1\" lists them)"
                                             : did_you_mean(best)));
      }
      if (col.front() != '"' && col.find('.') != std::string::npos) col = "\"" + col + "\"";
      where += col;
      if (std::find(used.begin(), used.end(), col) == used.end()) used.push_back(col);
    } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const auto start = i;
      while (i < cond.size() && (std::isalnum(static_cast<unsigned char>(cond[i])) || cond[i] == '.' ||
                                 ((cond[i] == '-' || cond[i] == '+') && (cond[i - 1] == 'e' || cond[i - 1] == 'E'))))
        ++i;
      where += cond.substr(start, i - start);
    } else if (c == '\'') {
      const auto end = cond.find('\'', i + 1);
      if (end == std::string::npos) throw Error("--window: unterminated string literal");
      where += cond.substr(i, end - i + 1);
      i = end + 1;
    } else if (std::string("<>=!()+-*/,").find(c) != std::string::npos) {
      where += c;
      ++i;
    } else {
      throw Error(fmt::format("--window: unexpected character '{}' at column {} (conditions use column names, numbers, "
                              "comparisons, and/or/not)", c, i + 1));
    }
  }
  std::string cols = "power_W, speed_m_per_s";
  for (const auto& u : used)
    if (u != "power_W" && u != "speed_m_per_s") cols += ", " + u;
  if (known.count("regime") && std::find(used.begin(), used.end(), "regime") == used.end()) cols += ", regime";
  const std::string from = campaign.empty() ? "results" : "campaign_results";
  const std::string filter = campaign.empty() ? "" : fmt::format("campaign = '{}' AND ", [&] {
    std::string q;
    for (char ch : campaign) q += ch == '\'' ? std::string("''") : std::string(1, ch);
    return q;
  }());
  return fmt::format("SELECT DISTINCT {} FROM {} WHERE {}({}) ORDER BY power_W, speed_m_per_s", cols, from, filter, where);
}

}  // namespace lpbf::campaign
