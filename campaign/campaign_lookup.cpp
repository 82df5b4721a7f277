#include "campaign/campaign_lookup.hpp"

#include <vector>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "campaign/sqlite.hpp"
#include "solver/base/error.hpp"

namespace lpbf::campaign {

void require_campaign(Db& db, const std::string& name) {
  Stmt s(db, "SELECT name FROM campaign ORDER BY campaign_id");
  std::vector<std::string> known;
  while (s.step()) {
    if (s.text(0) == name) return;
    known.push_back("'" + s.text(0) + "'");
  }
  throw Error(fmt::format("{}: no campaign named '{}'; {}", db.path(), name,
                          known.empty() ? std::string("the database holds no campaign yet")
                                        : fmt::format("campaigns in it: {}", fmt::join(known, ", "))));
}

}  // namespace lpbf::campaign
