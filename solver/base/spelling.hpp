#pragma once
// "Did you mean" hints for unknown keys and column names, shared by every file parser.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace lpbf {

// Levenshtein distance (insert, delete, substitute each cost 1).
std::size_t edit_distance(std::string_view a, std::string_view b);

// The known word closest to `unknown`, or "" when none is within max(3, |unknown|/3) edits
// (a hint that far away misleads more than it helps).
std::string closest_word(std::string_view unknown, const std::vector<std::string>& known);

// " (did you mean 'x'?)" for a hint x, "" for none: the one wording of every such message.
std::string did_you_mean(std::string_view hint);
// The same for the known word closest to `unknown`.
std::string did_you_mean(std::string_view unknown, const std::vector<std::string>& known);

}  // namespace lpbf
