#pragma once
// Where `lpbf` finds what it did not compile in: the plotting scripts, the designs and the
// reference data (installed under PREFIX/share/lpbf, or the source tree of a build), and the
// Python that runs the scripts.
#include <filesystem>
#include <string>

namespace lpbf::app {

// PREFIX/share/lpbf when this executable is PREFIX/bin/lpbf and that folder holds scripts/,
// else the source tree the build was configured from. Throws lpbf::Error when neither has them.
std::filesystem::path resource_root();

// resource_root()/scripts/NAME; throws lpbf::Error naming both places looked in.
std::filesystem::path script_path(const std::string& name);

// $LPBF_PYTHON if set, else the first python3 on PATH (then /usr/bin/python3) that imports
// matplotlib and numpy; with none, the first python3 found.
std::string python_interpreter();

}  // namespace lpbf::app
