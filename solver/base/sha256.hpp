#pragma once
// SHA-256 (OpenSSL EVP): scene hashes in summaries, case and bed ids, artifact checksums.
#include <filesystem>
#include <string>
#include <string_view>

namespace lpbf {

// Lower-case hex digest of `data`.
std::string sha256_hex(std::string_view data);

// Digest of a file's bytes, streamed; throws lpbf::Error if it cannot be read.
std::string sha256_file(const std::filesystem::path& file);

}  // namespace lpbf
