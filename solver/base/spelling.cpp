#include "solver/base/spelling.hpp"

#include <algorithm>
#include <limits>

namespace lpbf {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string closest_word(std::string_view unknown, const std::vector<std::string>& known) {
  std::size_t best = std::numeric_limits<std::size_t>::max();
  std::string best_word;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(unknown, k);
    if (d < best) {
      best = d;
      best_word = k;
    }
  }
  const std::size_t limit = std::max<std::size_t>(3, unknown.size() / 3);
  return best <= limit ? best_word : std::string{};
}

std::string did_you_mean(std::string_view hint) {
  return hint.empty() ? std::string() : " (did you mean '" + std::string(hint) + "'?)";
}

std::string did_you_mean(std::string_view unknown, const std::vector<std::string>& known) {
  return did_you_mean(closest_word(unknown, known));
}

}  // namespace lpbf
