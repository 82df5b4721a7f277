// `lpbf report --db F.db [--campaign NAME] --out DIR`: DIR/index.html, a self-contained page
// about the database (campaign/report/campaign_report.hpp).
#include <memory>

#include <fmt/core.h>

#include "campaign/report/campaign_report.hpp"
#include "lpbf_version.hpp"
#include "solver/app/verbs.hpp"

namespace lpbf::app {

void register_report(CLI::App& app) {
  auto o = std::make_shared<report::ReportRequest>();
  auto* r = app.add_subcommand("report", "Write DIR/index.html: summary, process window, fits, accuracy study, failures (one "
                                         "self-contained page)");
  r->add_option("--db", o->db_path, "results database")->required();
  r->add_option("--campaign", o->campaign, "only this campaign (default: every campaign in the database)");
  r->add_option("--out", o->out_dir, "directory to write index.html into (created if missing)")->required();
  r->callback([o] {
    o->generator = fmt::format("lpbf {} ({})", kVersion, kGitDescribe);
    const auto page = report::write_campaign_report(*o);
    fmt::print("report: {}\n", page.string());
  });
}

}  // namespace lpbf::app
