#pragma once
// Named query `--window "melt_depth_m > 30e-6 and alpha_ms > 0.9"`: a condition over the
// columns of the `results` view (dotted scene keys allowed) turned into one SELECT that lists
// the power/speed points satisfying it. The condition is tokenised and every name checked
// against the view, so it cannot smuggle in other SQL; a typo gets the closest column.
#include <string>
#include <vector>

namespace lpbf::campaign {

// `columns`: the view's column names. `campaign`: "" for all cases, else filter by campaign.
std::string window_sql(const std::string& condition, const std::vector<std::string>& columns, const std::string& campaign);

}  // namespace lpbf::campaign
