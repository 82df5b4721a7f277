#pragma once
// `lpbf report`: one self-contained HTML page (inline SVG and CSS, no scripts, nothing fetched)
// describing a results database, or one campaign of it, section by section (sections.hpp).
#include <filesystem>
#include <string>

namespace lpbf::report {

struct ReportRequest {
  std::string db_path;
  std::string campaign;           // "" = every campaign
  std::filesystem::path out_dir;  // gets index.html
  std::string generator;          // who wrote it, e.g. "lpbf 0.1.0 (3d78287)"
};

// The page; reads the database only. Throws lpbf::Error for a missing database or campaign.
std::string campaign_report_html(const ReportRequest& request);

// Writes out_dir/index.html (creating out_dir; replacing the page by rename, so a reader never
// sees half of it) and returns its path. Refuses a path that would land on the database.
std::filesystem::path write_campaign_report(const ReportRequest& request);

}  // namespace lpbf::report
