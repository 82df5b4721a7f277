#include "campaign/output_guard.hpp"

#include <sys/stat.h>

#include <array>
#include <optional>
#include <utility>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::campaign {

namespace fs = std::filesystem;

namespace {

// The path a write to `p` lands on: symlinks followed even when they dangle (a link to a -wal
// that does not exist yet would create it), the rest normalised.
fs::path landing_path(fs::path p) {
  std::error_code ec;
  p = fs::absolute(p, ec);
  for (int hop = 0; hop < 40 && fs::is_symlink(p, ec); ++hop) {
    const fs::path target = fs::read_symlink(p, ec);
    if (ec) break;
    p = (target.is_absolute() ? target : p.parent_path() / target).lexically_normal();
  }
  const fs::path resolved = fs::weakly_canonical(p, ec);
  return ec ? p.lexically_normal() : resolved;
}

std::optional<std::pair<dev_t, ino_t>> file_identity(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return std::nullopt;
  return std::pair{st.st_dev, st.st_ino};
}

}  // namespace

void refuse_output_onto_database(const std::string& option, const fs::path& out, const fs::path& db) {
  if (out.empty() || db.empty()) return;
  const fs::path target = landing_path(out);
  const auto target_id = file_identity(out);
  // SQLite names the companions after the database's resolved path, so both spellings count.
  const std::array<fs::path, 2> bases = {db, landing_path(db)};
  for (const char* suffix : {"", "-wal", "-shm"}) {
    for (const auto& base : bases) {
      const fs::path file = base.string() + suffix;
      const auto id = file_identity(file);
      if (landing_path(file) != target && !(id && target_id && *id == *target_id)) continue;
      const std::string where = bases[1] == fs::absolute(db).lexically_normal() ? db.string()
                                                                                : fmt::format("{} ({})", db.string(), bases[1].string());
      const std::string what = *suffix ? fmt::format("the {} file of the results database {}", suffix, where)
                                       : fmt::format("the results database {}", where);
      throw Error(fmt::format("{} {}: that is {} (by name or through a link); refusing to overwrite it. "
                              "Nothing was written; choose another output file",
                              option, out.string(), what));
    }
  }
}

}  // namespace lpbf::campaign
