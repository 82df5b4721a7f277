#include "campaign/app/resources.hpp"

#include <cstdlib>
#include <string_view>
#include <system_error>
#include <vector>

#include <unistd.h>

#include <fmt/core.h>

#include "campaign/process.hpp"
#include "solver/app/verbs.hpp"
#include "solver/base/error.hpp"

namespace lpbf::app {

namespace fs = std::filesystem;

namespace {

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// PREFIX/bin/lpbf -> PREFIX/share/lpbf (the layout `cmake --install` makes).
fs::path installed_root() {
  const fs::path bin = executable_dir();
  return bin.empty() ? fs::path() : (bin / LPBF_SHARE_FROM_BIN).lexically_normal();
}

}  // namespace

fs::path resource_root() {
  const fs::path installed = installed_root();
  if (!installed.empty() && fs::is_directory(installed / "scripts")) return installed;
  const fs::path source = LPBF_SOURCE_TREE;
  if (fs::is_directory(source / "scripts")) return source;
  throw Error(fmt::format("lpbf's scripts are neither in {} (an installed lpbf) nor in {} (its build's source "
                          "tree); reinstall with `cmake --install BUILD --prefix PREFIX`",
                          (installed / "scripts").string(), (source / "scripts").string()));
}

fs::path script_path(const std::string& name) {
  const fs::path p = resource_root() / "scripts" / name;
  if (!fs::is_regular_file(p)) throw Error(fmt::format("plotting script {} not found", p.string()));
  return p;
}

std::string python_interpreter() {
  if (const char* env = std::getenv("LPBF_PYTHON"); env && *env) return env;
  // Every python3 on PATH, then /usr/bin/python3: the first that can import what the scripts
  // need wins (a pyenv or venv python3 first on PATH often lacks matplotlib).
  std::vector<std::string> candidates;
  if (const char* path = std::getenv("PATH")) {
    std::string_view rest = path;
    while (!rest.empty()) {
      const auto colon = rest.find(':');
      const std::string_view dir = rest.substr(0, colon);
      rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
      if (dir.empty()) continue;
      const fs::path candidate = fs::path(dir) / "python3";
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) candidates.push_back(candidate.string());
    }
  }
  candidates.push_back("/usr/bin/python3");
  for (const auto& c : candidates) {
    try {
      campaign::capture_output({c, "-c", "import matplotlib, numpy"}, 60.0);
      return c;
    } catch (const Error&) {
    }
  }
  return candidates.front();  // its own error will name the missing module
}

void register_paths(CLI::App& app) {
  auto* paths = app.add_subcommand("paths", "Where this lpbf finds its plotting scripts, designs, data and Python");
  paths->callback([] {
    const fs::path root = resource_root();
    fmt::print("scripts {}\ndesigns {}\ndata    {}\npython  {}\n", (root / "scripts").string(), (root / "designs").string(),
               (root / "data").string(), python_interpreter());
  });
}

}  // namespace lpbf::app
