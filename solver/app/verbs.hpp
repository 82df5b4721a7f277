#pragma once
// Each verb of `lpbf` registers its CLI11 subcommand here; main.cpp calls every register_*.
// Adding a verb: one .cpp in solver/app or campaign/app, one line below, one line in main.cpp.
#include <CLI/CLI.hpp>

namespace lpbf::app {

void register_scene(CLI::App& app);
void register_solve(CLI::App& app);
void register_kinetics(CLI::App& app);

}  // namespace lpbf::app
