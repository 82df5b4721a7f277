#include "campaign/report/campaign_report.hpp"

#include <fstream>

#include <fmt/core.h>

#include "campaign/output_guard.hpp"
#include "campaign/report/html.hpp"
#include "campaign/report/sections.hpp"
#include "campaign/store/database.hpp"
#include "solver/base/error.hpp"

namespace lpbf::report {

namespace fs = std::filesystem;

namespace {

constexpr const char* kStyle = R"css(
body { font-family: sans-serif; margin: 0 auto; max-width: 1400px; padding: 0 1.5em 3em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 2px solid #2c7bb6; padding-bottom: 0.2em; margin-top: 2em; }
nav a { margin-right: 1.2em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f4f8; } table.facts td:first-child { font-weight: bold; white-space: nowrap; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.85em; max-height: 30em; }
figure { margin: 0.6em 1em 0.6em 0; display: inline-block; } .row { display: flex; flex-wrap: wrap; }
.absent { color: #666; font-style: italic; } .warning { color: #a33; } .provenance { color: #444; }
)css";

}  // namespace

std::string campaign_report_html(const ReportRequest& req) {
  auto db = campaign::open_reader(req.db_path);
  const campaign::ReportReader reader(*db, req.campaign);
  const Provenance prov{req.db_path, req.generator, campaign::utc_now()};
  const std::string title = req.campaign.empty() ? fmt::format("lpbf report: {}", fs::path(req.db_path).filename().string())
                                                 : fmt::format("lpbf report: campaign {}", req.campaign);
  std::string nav;
  static const char* names[] = {"Summary", "Process window", "Cross-validation", "Calibration", "Accuracy vs cost", "Failures",
                                "Fields"};
  for (std::size_t i = 0; i < kSectionIds.size(); ++i) nav += fmt::format("<a href=\"#{}\">{}</a>", kSectionIds[i], names[i]);
  std::string page = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>"
      "<link rel=\"icon\" href=\"data:,\"><meta name=\"viewport\" content=\"width=device-width\">"
      "<style>{1}</style></head><body><h1>{0}</h1><nav>{2}</nav>\n",
      esc(title), kStyle, nav);
  page += summary_section(reader, prov);
  page += window_section(reader);
  page += cross_validation_section(reader);
  page += calibration_section(reader);
  page += accuracy_section(*db, reader);
  page += failures_section(reader);
  page += fields_section(reader);
  return page + "</body></html>\n";
}

fs::path write_campaign_report(const ReportRequest& req) {
  const fs::path page = req.out_dir / "index.html", tmp = req.out_dir / ".index.html.part";
  campaign::refuse_output_onto_database("--out", req.out_dir, req.db_path);
  campaign::refuse_output_onto_database("--out", page, req.db_path);
  campaign::refuse_output_onto_database("--out", tmp, req.db_path);
  const std::string html = campaign_report_html(req);
  std::error_code ec;
  fs::create_directories(req.out_dir, ec);
  if (ec || !fs::is_directory(req.out_dir))
    throw Error(fmt::format("--out {}: cannot create the report directory{}", req.out_dir.string(), ec ? ": " + ec.message() : ""));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << html;
    out.close();
    if (!out) throw Error(fmt::format("{}: cannot write the report (disk full or no permission?)", tmp.string()));
  }
  fs::rename(tmp, page, ec);
  if (ec) throw Error(fmt::format("{}: cannot move the report into place: {}", page.string(), ec.message()));
  return page;
}

}  // namespace lpbf::report
