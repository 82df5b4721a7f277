// The sections on how the campaigns ran: summary and provenance, failures, kept fields.
#include <filesystem>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/report/html.hpp"
#include "campaign/report/sections.hpp"

namespace lpbf::report {

namespace fs = std::filesystem;

namespace {

std::string duration_text(double s) {
  if (s < 120) return fmt::format("{:.1f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.2f} h", s / 3600);
}

std::string solver_text(const std::string& solver_json) {
  try {
    return nlohmann::json::parse(solver_json).dump(2);
  } catch (const nlohmann::json::exception&) {
    return solver_json;
  }
}

std::string file_link(const std::string& path, const std::string& text) {
  return fmt::format("<a href=\"file://{}\">{}</a>", esc(fs::absolute(path).string()), esc(text));
}

std::string one_campaign(const campaign::ReportCampaign& c) {
  std::string out = fmt::format("<h3>Campaign {}</h3><p>{}</p>", esc(c.name), esc(c.description));
  std::string counts;
  std::int64_t cases = 0;
  for (const auto& [status, n] : c.status_counts) {
    counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", n, status);
    cases += n;
  }
  std::string factors;
  for (const auto& k : c.factor_keys) factors += (factors.empty() ? "" : ", ") + k;
  Table t({"", ""}, "facts");
  t.row({"created", esc(c.created_utc)})
      .row({"factors", fmt::format("<code>{}</code>", esc(factors.empty() ? "-" : factors))})
      .row({"design points", fmt::format("{} ({} dropped by a constraint)", c.points, c.dropped)})
      .row({"cases by status", fmt::format("{} case(s): {}", cases, esc(counts.empty() ? "none" : counts))})
      .row({"attempts", fmt::format("{} (solver wall time summed over attempts: {})", c.attempts, duration_text(c.attempts_wall_s))})
      .row({"campaign wall time", c.manager_wall_s ? duration_text(*c.manager_wall_s) + " (summed over manager runs)" : "-"});
  // A calibration adds one batch per round: past a few, the batches fold away.
  const bool fold = c.batches.size() > 3;
  Table batches({"batch", "sampler", "points", "added", "design", "solver"});
  std::string texts;
  for (const auto& b : c.batches) {
    (fold ? batches : t).row(fold ? std::vector<std::string>{fmt::format("{}", b.batch), esc(b.sampler), fmt::format("{}", b.samples),
                                                             esc(b.added_utc), fmt::format("<code>{}</code>", esc(b.design_path)),
                                                             fmt::format("<code>{}</code>", esc(b.solver_identity))}
                                  : std::vector<std::string>{fmt::format("batch {}", b.batch),
                                                             fmt::format("{} sampler, {} point(s), added {}; design <code>{}</code>; "
                                                                         "solver <code>{}</code>",
                                                                         esc(b.sampler), b.samples, esc(b.added_utc),
                                                                         esc(b.design_path), esc(b.solver_identity))});
    texts += details(fmt::format("design text of batch {} ({})", b.batch, b.design_path), pre(b.design_toml));
    texts += details(fmt::format("solver of batch {}", b.batch), pre(solver_text(b.solver_json)));
  }
  if (fold) t.row({"batches", fmt::format("{} (listed below)", c.batches.size())});
  out += t.html();
  if (fold) return out + details(fmt::format("{} batches, their designs and solvers", c.batches.size()), batches.html() + texts);
  return out + texts;
}

}  // namespace

std::string summary_section(const campaign::ReportReader& reader, const Provenance& p) {
  std::string body = fmt::format("<p class=\"provenance\">Database <code>{}</code>; written {} by {}.</p>", esc(p.db_path),
                                 esc(p.written_utc), esc(p.generator));
  for (const auto& c : reader.campaigns()) body += one_campaign(c);
  if (reader.campaigns().empty()) body += absent("No campaign in this database.");
  return section("summary", "Summary and provenance", body);
}

std::string failures_section(const campaign::ReportReader& reader) {
  const auto list = reader.failures();
  if (list.empty()) return section("failures", "Failures", absent("No failed case: every case that ran finished ok."));
  Table t({"campaign", "case", "power [W]", "speed [m/s]", "status", "attempts", "exit code", "signal", "wall [s]", "reason"});
  std::string tails;
  for (const auto& f : list) {
    t.row({esc(f.campaign), fmt::format("<code>{}</code>", esc(f.case_id.substr(0, 12))), number(f.power_W, "{:g}"),
           number(f.speed_m_per_s, "{:g}"), esc(f.status), fmt::format("{}", f.attempts),
           f.exit_code ? fmt::format("{}", *f.exit_code) : "-", f.term_signal ? fmt::format("{}", *f.term_signal) : "-",
           number(f.wall_s, "{:.1f}"), esc(f.reason)});
    if (!f.stderr_tail.empty())
      tails += details(fmt::format("stderr tail of {} ({}, {})", f.case_id.substr(0, 12), f.campaign, f.status), pre(f.stderr_tail));
  }
  return section("failures", "Failures",
                 fmt::format("<p>{} case(s) did not finish ok (latest attempt shown).</p>", list.size()) + t.html() + tails);
}

std::string fields_section(const campaign::ReportReader& reader) {
  const auto list = reader.fields();
  if (list.empty())
    return section("fields", "Fields and cross-sections",
                   absent("No case kept its fields (set output.snapshots_s in the scene to keep fields.h5 + fields.xdmf)."));
  Table t({"campaign", "case", "power [W]", "speed [m/s]", "files", "cross-section"});
  for (std::size_t i = 0; i < list.size();) {
    const auto& f = list[i];
    std::string files;
    const fs::path dir = fs::path(f.path).parent_path();
    for (; i < list.size() && list[i].case_id == f.case_id; ++i) {
      if (!files.empty()) files += ' ';
      files += file_link(list[i].path, fmt::format("{} ({:.1f} MB)", list[i].kind, list[i].bytes / 1e6));
    }
    // scripts/plot_case.py writes its picture beside the fields.
    const fs::path image = dir / "melt_pool.png";
    std::error_code ec;
    t.row({esc(f.campaign), fmt::format("<code>{}</code>", esc(f.case_id.substr(0, 12))), number(f.power_W, "{:g}"),
           number(f.speed_m_per_s, "{:g}"), files,
           fs::exists(image, ec) ? file_link(image.string(), "melt_pool.png")
                                 : fmt::format("none yet: <code>scripts/plot_case.py {}</code>", esc(dir.string()))});
  }
  return section("fields", "Fields and cross-sections", t.html());
}

}  // namespace lpbf::report
