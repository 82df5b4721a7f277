// `lpbf db check --db F.db` and `lpbf db snapshot --db F.db --out share.db`.
#include <cstdio>
#include <memory>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "campaign/output_guard.hpp"
#include "campaign/store/db_check.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"

namespace lpbf::app {

void register_db(CLI::App& app) {
  auto* db = app.add_subcommand("db", "Results-database maintenance: integrity check, shareable snapshot");
  db->require_subcommand(1);
  struct Opts {
    std::string db, out;
    bool json = false, quick = false;
  };
  auto o = std::make_shared<Opts>();

  auto* check = db->add_subcommand("check", "integrity_check, foreign keys, artifacts and beds present with their checksums");
  check->add_option("--db", o->db, "results database")->required();
  check->add_flag("--json", o->json, "print the report as JSON");
  check->add_flag("--quick", o->quick, "check file existence and size only, not SHA-256");
  check->callback([o] {
    const auto r = campaign::check_database(o->db, !o->quick);
    if (o->json) {
      nlohmann::json j = {{"ok", r.ok()}, {"schema_version", r.schema_version}, {"cases", r.cases},
                          {"attempts", r.attempts}, {"results", r.results}, {"artifacts", r.artifacts},
                          {"findings", nlohmann::json::array()}};
      for (const auto& f : r.findings) j["findings"].push_back({{"what", f.what}, {"detail", f.detail}});
      fmt::print("{}\n", j.dump(2));
    } else {
      fmt::print("{}: schema {}, {} cases, {} attempts, {} results, {} artifacts\n", o->db, r.schema_version, r.cases,
                 r.attempts, r.results, r.artifacts);
      for (const auto& f : r.findings) fmt::print("  {:<18} {}\n", f.what, f.detail);
      fmt::print("{}\n", r.ok() ? "ok" : fmt::format("{} problem(s) found", r.findings.size()));
    }
    if (!r.ok()) throw Error(fmt::format("db check: {} problem(s) in {}", r.findings.size(), o->db));
  });

  auto* snap = db->add_subcommand("snapshot", "write one self-contained copy (VACUUM INTO), safe while a campaign runs");
  snap->add_option("--db", o->db, "results database")->required();
  snap->add_option("--out", o->out, "new file to write")->required();
  snap->callback([o] {
    campaign::refuse_output_onto_database("--out", o->out, o->db);
    campaign::snapshot_database(o->db, o->out);
    fmt::print("{} -> {} ({} bytes)\n", o->db, o->out, std::filesystem::file_size(o->out));
  });
}

}  // namespace lpbf::app
