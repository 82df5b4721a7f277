// `lpbf query --db F.db STATEMENT` (one read-only statement) and the named query `--window CONDITION`,
// which lists the power/speed points whose results satisfy a condition.
#include <cstdio>
#include <memory>

#include <fmt/core.h>

#include "campaign/output_guard.hpp"
#include "campaign/rows.hpp"
#include "campaign/store/results_reader.hpp"
#include "campaign/store/user_query.hpp"
#include "campaign/store/window_query.hpp"
#include "solver/app/cli_checks.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"

namespace lpbf::app {

void register_query(CLI::App& app) {
  struct Opts {
    std::string db, sql, format = "table", window, campaign;
  };
  auto o = std::make_shared<Opts>();
  auto* q = app.add_subcommand("query", "Run one read-only statement (or a named query) on a results database");
  q->add_option("sql", o->sql, fmt::format("SQL statement, e.g. \"{}\"", campaign::kExampleQuery));
  q->add_option("--db", o->db, "results database")->required();
  one_of(q->add_option("--format", o->format, "table | csv | json"), {"table", "csv", "json"});
  q->add_option("--window", o->window, "named query: the points satisfying a condition, e.g. \"melt_depth_m > 30e-6 and alpha_ms > 0.9\"");
  q->add_option("--campaign", o->campaign, "with --window: only this campaign's points");
  q->callback([o] {
    if (o->sql.empty() == o->window.empty()) throw Error("query: give either an SQL statement or --window CONDITION");
    campaign::ResultsReader rd(o->db);
    const std::string sql = o->window.empty() ? o->sql : campaign::window_sql(o->window, rd.results_columns(), o->campaign);
    auto s = rd.user_query(sql);
    campaign::print_rows(s, campaign::parse_row_format(o->format), stdout);
  });
}

void register_export(CLI::App& app) {
  struct Opts {
    std::string db, format = "csv", campaign, out;
  };
  auto o = std::make_shared<Opts>();
  auto* e = app.add_subcommand("export", "Write every finished case (parameters and results) as CSV or JSON");
  e->add_option("--db", o->db, "results database")->required();
  one_of(e->add_option("--format", o->format, "csv | json"), {"csv", "json"});
  e->add_option("--campaign", o->campaign, "only this campaign (rows then carry campaign and point_index)");
  e->add_option("-o,--out", o->out, "output file (default: stdout)");
  e->callback([o] {
    campaign::refuse_output_onto_database("--out", o->out, o->db);
    campaign::ResultsReader rd(o->db);
    if (!o->campaign.empty()) rd.require_campaign(o->campaign);
    auto s = rd.export_rows(o->campaign);
    std::FILE* out = o->out.empty() ? stdout : std::fopen(o->out.c_str(), "w");
    if (!out) throw Error(fmt::format("{}: cannot write", o->out));
    const long rows = campaign::print_rows(s, campaign::parse_row_format(o->format), out);
    if (out != stdout) {
      std::fclose(out);
      fmt::print(stderr, "export: {} rows -> {}\n", rows, o->out);
    }
  });
}

}  // namespace lpbf::app
