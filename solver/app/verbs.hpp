#pragma once
// Each verb of `lpbf` registers its CLI11 subcommand here; main.cpp calls every register_*.
// Adding a verb: one .cpp in solver/app or campaign/app, one line below, one line in main.cpp.
#include <CLI/CLI.hpp>

namespace lpbf::app {

void register_scene(CLI::App& app);
void register_solve(CLI::App& app);
void register_kinetics(CLI::App& app);
void register_campaign(CLI::App& app);  // campaign/app: run, extend, status
void register_query(CLI::App& app);     // campaign/app: query, --window
void register_export(CLI::App& app);    // campaign/app: export csv|json
void register_db(CLI::App& app);        // campaign/app: db check | db snapshot
void register_surrogate(CLI::App& app); // campaign/app: surrogate fit | predict | map
void register_calibrate(CLI::App& app); // campaign/app: calibrate CALIB.toml --db F.db
void register_study(CLI::App& app);     // campaign/app: study accuracy (fidelity ladder as a campaign)
void register_bed(CLI::App& app);
void register_report(CLI::App& app);    // campaign/app: report --db F.db --out DIR (one HTML page)
void register_paths(CLI::App& app);     // campaign/app/resources.cpp: where scripts, designs, data are

}  // namespace lpbf::app
