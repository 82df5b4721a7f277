#include "solver/io/text_file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/core.h>

#include "solver/base/error.hpp"

namespace lpbf::io {

namespace fs = std::filesystem;

std::string_view strip_utf8_bom(std::string_view text) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (text.substr(0, kBom.size()) == kBom) text.remove_prefix(kBom.size());
  return text;
}

std::string read_text_file(const fs::path& file, std::string_view what) {
  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (status.type() == fs::file_type::not_found)
    throw Error(fmt::format("{}: {} not found (no such file)", file.string(), what));
  if (status.type() == fs::file_type::directory)
    throw Error(fmt::format("{}: {} is a directory, expected a file", file.string(), what));
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw Error(fmt::format("{}: cannot read the {}: {}", file.string(), what,
                            err ? std::strerror(err) : (ec ? ec.message() : "open failed")));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(fmt::format("{}: cannot read the {}: read error", file.string(), what));
  return std::move(ss).str();
}

}  // namespace lpbf::io
